#pragma once
/// @file The one service runtime: a process serving one or more vehicles of one service,
/// with one participant, one endpoint per topic for all its vehicles and one event loop.
///
///   main.cpp:  int main(int c, char** v) { uvms::fuzzy::FuzzyService s; return uvms::runtime::run(s, c, v); }
///
/// run() parses the command line and environment once (options.hpp), configures the
/// service (bad input: one line, exit 2), applies the scheduling, creates the participant,
/// the service's endpoints and one Vehicle per hosted vehicle, waits (bounded) for the
/// service's peers (exit 3 when missing), then runs the loop until every vehicle is done or
/// a stop is requested (SIGINT/SIGTERM), writes each vehicle's stats file and releases every
/// entity (readers first, so no callback reaches a vehicle being destroyed).
///
/// Where work runs: every sample is joined into its vehicle's inputs in the Fast DDS thread
/// that received it (the participant's receive thread for all vehicles: the WaitSet's job),
/// and a step due then runs there too, so a hop of the critical path costs one thread
/// wake-up, not two. The loop thread does what time asks for: the real-time ticker, waits
/// with a deadline, heartbeats (4 Hz) and loop statistics (1 Hz) of every vehicle, the
/// lockstep "still waiting for X at step k" lines, the end of a run whose plant left, and
/// the writes a DDS thread could not make without waiting.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/exit_codes.hpp>
#include <uvms/runtime/logging.hpp>
#include <uvms/runtime/options.hpp>
#include <uvms/runtime/participant.hpp>
#include <uvms/runtime/refusal_log.hpp>
#include <uvms/runtime/run_end.hpp>
#include <uvms/runtime/scheduling.hpp>
#include <uvms/runtime/vehicle.hpp>

namespace uvms::runtime {

struct ServiceInfo {
  const char* name;         ///< "fuzzy": uvms-fuzzy, fuzzy.stats.json, log lines [fuzzy]
  const char* description;  ///< --help headline
  Path path;                ///< on the critical path or off it (scheduling)
  /// False: UDP only. Fast DDS 2.9's SHM port mutex throws (and aborts the process) when a
  /// peer holds it past 1 s, which a loaded machine does: a reader of every topic is the
  /// first to meet it and gains nothing from SHM's latency.
  bool shared_memory = true;
};

class Process;

/// What a service provides. Every member runs in the main (loop) thread.
class Service {
 public:
  virtual ~Service() = default;
  virtual ServiceInfo info() const = 0;
  /// Its own options and checks (before parsing).
  virtual void addOptions(CommandLine&) {}
  /// Validates its configuration (the scenario): throw std::invalid_argument (one line) for
  /// bad input (exit 2). Calls Process::setRun().
  virtual void configure(Process& process) = 0;
  /// Creates its writers and ports (Process::writer, Process::port).
  virtual void open(Process& process) = 0;
  virtual std::unique_ptr<Vehicle> makeVehicle(Process& process, std::size_t index) = 0;
  /// Named conditions to meet before the loop starts (its peers); none by default.
  virtual std::vector<std::pair<std::string, std::function<bool()>>> readiness(Process&) { return {}; }
  /// After readiness, before the loop (e.g. the plant's settle time and start gate); false
  /// when stopped meanwhile.
  virtual bool startup(Process&) { return true; }
  /// After the loop, before the vehicles finish (e.g. the plant's wait for its last acks).
  virtual void shutdown(Process&) {}
  /// Every 100 ms in the loop thread, no vehicle lock held (DDS status queries are safe here).
  virtual void poll(Process&) {}
  /// The exit code of a run that ended without error (after the vehicles finished).
  virtual int exitCode(Process&) { return kExitOk; }
};

/// Parses, runs and tears down; returns the exit code (exit_codes.hpp).
int run(Service& service, int argc, char** argv);

class PortBase {
 public:
  virtual ~PortBase() = default;
  virtual void open() = 0;
  virtual void close() = 0;
  virtual int matched() const = 0;
  virtual void pollMissed() = 0;
  virtual const char* topic() const = 0;
  /// Samples for vehicles this process does not serve (or does not read this topic for).
  virtual std::uint64_t foreign() const = 0;
  /// Of those, samples in a vehicle's partition for a vehicle the process does not serve
  /// (refused as kWrongVehicle; requests reach every vehicle's service, so not theirs).
  virtual std::uint64_t wrongVehicle() const = 0;
  /// The input of vehicle `index` on this topic: its refusals by reason (null: none attached).
  virtual const Rejections* rejected(std::size_t index) const = 0;
};

/// The per-step streams, whose steps only grow per writer (WriterSteps, "not monotone").
template <class T>
inline constexpr bool kGrowingSteps = false;
template <>
inline constexpr bool kGrowingSteps<::uvms::PlantState> = true;
template <>
inline constexpr bool kGrowingSteps<::uvms::Reference> = true;
template <>
inline constexpr bool kGrowingSteps<::uvms::DisturbanceApplied> = true;
template <>
inline constexpr bool kGrowingSteps<::uvms::Compensation> = true;
template <>
inline constexpr bool kGrowingSteps<::uvms::ActuatorCommand> = true;

/// One reader of a topic for every vehicle of the process: each sample goes to the input
/// its vehicle attached (the vehicle's lock held), then to the vehicle's onSample(); a
/// refusal goes to the process's RefusalLog with the sample's writer.
template <class T>
class Port final : public PortBase {
 public:
  Port(Process& process, const TopicSpec& spec, const char* profile);
  void attach(Vehicle& vehicle, InputOf<T>& input) {
    inputs_.at(vehicle.index()) = &input;
    if constexpr (kGrowingSteps<T>) input.checkWriterSteps();
  }
  void open() override;
  void close() override { reader_.reset(); }
  int matched() const override { return reader_ ? reader_->matched() : 0; }
  void pollMissed() override {
    if (reader_) reader_->pollMissed();
  }
  const char* topic() const override { return spec_.name; }
  std::uint64_t foreign() const override { return foreign_.load(); }
  std::uint64_t wrongVehicle() const override { return wrong_vehicle_.load(); }
  const Rejections* rejected(std::size_t index) const override {
    return index < inputs_.size() && inputs_[index] != nullptr ? &inputs_[index]->rejected() : nullptr;
  }
  Reader<T>* reader() { return reader_.get(); }

 private:
  void sink(const T& sample, std::int64_t arrival_ns, const WriterId& writer);
  Process& process_;
  TopicSpec spec_;
  const char* profile_;
  std::vector<InputOf<T>*> inputs_;
  std::unique_ptr<Reader<T>> reader_;
  std::atomic<std::uint64_t> foreign_{0};
  std::atomic<std::uint64_t> wrong_vehicle_{0};
};

class Process {
 public:
  Process(const ServiceInfo& info, Options options);
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  const ServiceInfo& info() const { return info_; }
  const Options& options() const { return options_; }
  ClockMode clock() const { return options_.clock; }
  bool lockstep() const { return options_.clock == ClockMode::kLockstep; }
  std::size_t vehicleCount() const { return static_cast<std::size_t>(options_.vehicles); }
  std::uint32_t vehicleId(std::size_t index) const { return options_.vehicle_id + static_cast<std::uint32_t>(index); }
  /// The vehicle's folder (--out with {id} replaced).
  std::string outDir(std::size_t index) const { return forVehicle(options_.out, vehicleId(index)); }
  Vehicle& vehicle(std::size_t index) { return *vehicles_.at(index); }

  /// The run: N steps (0..N-1; PlantState(N) ends it) of dt seconds.
  void setRun(std::uint64_t n_steps, double dt) {
    n_steps_ = n_steps;
    dt_ = dt;
  }
  std::uint64_t steps() const { return n_steps_; }
  double dt() const { return dt_; }
  /// Real time: the shortest wall-clock period of a step (dt, or 1 / --rate-hz when faster)
  /// [ns]; lockstep: 0. It moves the real-time inputs' windows (StepWindow).
  std::int64_t stepPeriodNs() const {
    if (lockstep() || dt_ <= 0.0) return 0;
    const double period = options_.rate_hz > 0.0 ? std::min(dt_, 1.0 / options_.rate_hz) : dt_;
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(period * 1e9));
  }

  Participant& participant() { return *participant_; }
  /// The process's writer of spec (created once).
  template <class T>
  Writer<T>& writer(const TopicSpec& spec);
  /// The process's port of spec (created once; its reader exists once the vehicles do).
  template <class T>
  Port<T>& port(const TopicSpec& spec, const char* profile = nullptr);
  /// The port of a topic if some vehicle reads it (null otherwise).
  PortBase* portOf(const TopicSpec& spec) const;

  /// Real time: tick(k, ...) of every vehicle at first_ns + k * period_ns, k = 1, 2, ...
  /// A tick found more than pause_ns late (> 0; the process was stopped or starved) resumes
  /// from now: the ticks missed are skipped (counted), never run in a burst, so step k stays
  /// at first_ns + k * period_ns. Later by less, the ticks are caught up (jitter).
  void startTicker(std::int64_t first_ns, std::int64_t period_ns, std::int64_t pause_ns = 0);
  /// Ticks skipped after pauses, and the pauses.
  std::uint64_t skippedTicks() const { return skipped_ticks_; }
  std::uint64_t pauses() const { return pauses_; }
  std::int64_t tickPeriod() const { return tick_period_; }
  /// Ticks that came a whole period late (the loop thread was not run in time).
  std::uint64_t deadlineMisses() const { return deadline_misses_; }

  void requestStop();
  bool stopping() const { return stop_.load(); }
  /// Sleeps (the loop thread, before the loop) until t [ns, monotonic]; false when stopped.
  bool sleepUntil(std::int64_t t);
  /// A vehicle's fatal error (logged): the process ends with exit 1.
  void fail(const std::string& why);
  bool failed() const { return failed_.load(); }

  // ---- for Vehicle and Port (internal)
  void wake(std::int64_t t);
  void deferred(Vehicle& vehicle);
  /// A sample of topic for vehicle from writer was refused (RefusalLog: a line per burst).
  void noteRefused(const WriterId& writer, const char* topic, std::uint32_t vehicle, Reject reason,
                   std::int64_t now);
  template <class Fn>
  void deliver(Vehicle& vehicle, Fn&& fn);

 private:
  friend int run(Service& service, int argc, char** argv);
  int runService(Service& service);
  bool open(Service& service);
  bool waitReady(Service& service, int& code);
  /// Lockstep: the PlantState port, opened only after waitReady (Vehicle::startInputs).
  PortBase* deferredClock() const;
  void loop(Service& service);
  void flushDeferred();
  void runTick(std::int64_t now);
  void publishTelemetry(std::int64_t now, bool stats, bool final);
  void fillRejections(std::size_t index, ::uvms::LoopStats& out) const;
  void watch(std::int64_t now, Service& service);
  void writeStatsFiles();
  void endRefusalBursts(std::int64_t now, bool all);
  /// Deletes every entity; past the writers' flush the rest is bounded (TeardownWatchdog),
  /// ending the process with exit_code if Fast DDS deadlocks there.
  void teardown(int exit_code);

  ServiceInfo info_;
  Options options_;
  std::uint64_t n_steps_ = 0;
  double dt_ = 0.0;
  std::unique_ptr<Participant> participant_;
  std::vector<std::unique_ptr<PortBase>> ports_;
  std::vector<std::pair<std::string, std::shared_ptr<void>>> writers_;
  std::vector<std::unique_ptr<Vehicle>> vehicles_;
  std::unique_ptr<Writer<::uvms::Heartbeat>> heartbeat_writer_;
  std::unique_ptr<Writer<::uvms::LoopStats>> stats_writer_;
  ::uvms::Heartbeat beat_;
  ::uvms::LoopStats loop_stats_;
  RefusalLog refusals_;
  std::vector<RefusalLog::Line> refusal_lines_;  // the loop thread's

  std::mutex loop_mutex_;
  std::condition_variable loop_cv_;
  bool notified_ = false;
  std::atomic<std::int64_t> target_{0};  // when the loop thread will look again [ns]
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::mutex deferred_mutex_;
  std::vector<Vehicle*> deferred_vehicles_;
  std::vector<Vehicle*> deferred_todo_;

  std::int64_t tick_first_ = 0;
  std::int64_t tick_period_ = 0;
  std::uint64_t next_tick_k_ = 1;
  std::int64_t tick_pause_ = 0;
  std::uint64_t skipped_ticks_ = 0;
  std::uint64_t pauses_ = 0;
  std::int64_t previous_tick_wake_ = 0;
  std::uint64_t deadline_misses_ = 0;
  std::int64_t next_beat_ = 0;
  std::int64_t next_stats_ = 0;
  std::int64_t next_watch_ = 0;
  std::vector<std::uint64_t> stuck_progress_;
  std::vector<std::int64_t> stuck_since_;
  std::vector<PlantGoneWatch> gone_;
  double loop_start_unix_s_ = 0.0;
};

// ---- templates

template <class T>
Writer<T>& Process::writer(const TopicSpec& spec) {
  for (auto& [name, w] : writers_)
    if (name == spec.name) return *static_cast<Writer<T>*>(w.get());
  auto* w = new Writer<T>(*participant_, spec);
  writers_.emplace_back(spec.name, std::shared_ptr<void>(w, [](void* p) { delete static_cast<Writer<T>*>(p); }));
  return *w;
}

template <class T>
Port<T>& Process::port(const TopicSpec& spec, const char* profile) {
  for (auto& p : ports_)
    if (std::string(p->topic()) == spec.name) return *static_cast<Port<T>*>(p.get());
  auto* p = new Port<T>(*this, spec, profile);
  ports_.emplace_back(p);
  return *p;
}

template <class T>
Port<T>::Port(Process& process, const TopicSpec& spec, const char* profile)
    : process_(process), spec_(spec), profile_(profile), inputs_(process.vehicleCount(), nullptr) {}

template <class T>
void Port<T>::open() {
  reader_ = std::make_unique<Reader<T>>(process_.participant(), spec_,
                                        [this](const T& s, std::int64_t t, const WriterId& w) { sink(s, t, w); },
                                        profile_);
}

template <class T>
void Port<T>::sink(const T& sample, std::int64_t arrival_ns, const WriterId& writer) {
  const std::uint32_t first = process_.vehicleId(0);
  const std::uint32_t id = sample.vehicle_id();
  const bool served = id >= first && id - first < inputs_.size();
  if (!served || inputs_[id - first] == nullptr) {
    foreign_.fetch_add(1, std::memory_order_relaxed);
    if (!served && spec_.vehicle_partition) {
      wrong_vehicle_.fetch_add(1, std::memory_order_relaxed);
      process_.noteRefused(writer, spec_.name, id, Reject::kWrongVehicle, arrival_ns);
    }
    return;
  }
  InputOf<T>& input = *inputs_[id - first];
  Vehicle& v = process_.vehicle(id - first);
  process_.deliver(v, [&] {
    if (const auto r = input.admit(sample, arrival_ns, writer))
      process_.noteRefused(writer, spec_.name, id, *r, arrival_ns);
    else
      v.onSample(input, arrival_ns);
  });
}

template <class Fn>
void Process::deliver(Vehicle& vehicle, Fn&& fn) {
  std::lock_guard<std::mutex> lock(vehicle.mutex());
  if (stop_.load() || vehicle.done()) return;
  LogTagScope tag(vehicle.logTag());
  try {
    fn();
  } catch (const std::exception& e) {
    fail(std::string("vehicle ") + std::to_string(vehicle.id()) + ": " + e.what());
  }
}

void noteWithheld(const char* topic, std::uint64_t step, Reject reason);

template <class T>
bool Output<T>::write(const T& sample) {
  if (guard_) {
    if (const auto r = guard_(sample)) {
      if (withheld_++ == 0) noteWithheld(writer_.spec().name, sample.step(), *r);
      return false;
    }
  }
  if (held_.empty() && writer_.tryWrite(sample)) {
    ++written_;
    return true;
  }
  if (!writer_.lossless()) {
    ++dropped_;
    return false;
  }
  // Kept in order behind the first refused one; the loop thread writes them.
  if (!held_.push(sample)) {
    ++dropped_;  // more than a batch behind a refusal: a vehicle that did not stop (a bug)
    return false;
  }
  ++deferred_;
  vehicle_.process().deferred(vehicle_);
  return true;
}

template <class T>
bool Output<T>::flushPending() {
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(vehicle_.mutex());
      const T* front = held_.front();
      if (front == nullptr) return true;
      front_ = *front;
    }
    if (!writer_.write(front_)) return false;  // retries until accepted; false: stopped
    std::lock_guard<std::mutex> lock(vehicle_.mutex());
    held_.pop(front_);
    ++written_;
  }
}

}  // namespace uvms::runtime
