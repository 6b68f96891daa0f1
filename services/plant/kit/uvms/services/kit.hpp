#pragma once
/// @file What the plant, reference and disturbance services share: the common command line
/// (--scenario, --vehicle-id, --clock, --rate-hz, --log-level, --out, --run-id), monotonic
/// time and absolute sleeps, loop statistics (percentiles without per-step allocation),
/// LoopStats/Heartbeat telemetry, the stats JSON file, and a reader that timestamps each
/// sample when its listener takes it (so latencies are measured at arrival, not when the
/// loop gets round to it).
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <uvms/stats/log_histogram.hpp>

#include <uvms/dds/inbox.hpp>
#include <uvms/dds/participant.hpp>
#include <uvms/dds/realtime.hpp>
#include <uvms/dds/run_end.hpp>
#include <uvms/sim/scenario.hpp>

namespace uvms::services {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;  ///< cannot start (DDS, peers missing) or failed
inline constexpr int kExitUsage = 2;    ///< bad arguments or configuration

enum class ClockMode { kLockstep, kRealtime };
const char* clockName(ClockMode mode);

/// The options every service executable takes (docs: services/README in the report).
struct Options {
  std::string scenario_file;      ///< --scenario: the JSON scenario (required)
  std::uint32_t vehicle_id = 0;   ///< --vehicle-id: key of every sample written/read
  int vehicles = 1;               ///< --vehicles: serve ids vehicle_id..+N-1 (vehicle_host.hpp)
  std::string clock;              ///< --clock as given ("" = scenario default = lockstep)
  ClockMode clock_mode = ClockMode::kLockstep;
  double rate_hz = 1000.0;        ///< --rate-hz: realtime loop rate [Hz]
  std::string log_level;          ///< --log-level (else $UVMS_LOG_LEVEL, else info)
  std::string out_dir = ".";      ///< --out: where <service>.stats.json goes
  std::string run_id;             ///< --run-id: tag written into the stats file
  std::string qos_file;           ///< --qos: Fast DDS XML (else $FASTRTPS_DEFAULT_PROFILES_FILE)
  std::uint32_t domain_id = 0;    ///< --domain (else $UVMS_DDS_DOMAIN, else 0)
  double ready_timeout_s = 30.0;  ///< --ready-timeout: bounded wait for peers [s]
  dds::RealtimeOptions realtime;  ///< --rt-priority, --cpu-affinity (uvms/dds/realtime.hpp)
};

/// Parses argv into options (extra adds service-specific options), loads and validates the
/// scenario, sets up logging and applies --rt-priority / --cpu-affinity (a warning when not
/// permitted). Returns -1 to go on, otherwise the exit code to return
/// (0 for --help, 2 with one line on stderr for anything invalid).
int parseCommandLine(int argc, char** argv, const std::string& service, Options& options,
                     sim::Scenario& scenario,
                     const std::function<void(CLI::App&)>& extra = nullptr);

/// The service of one vehicle: its options (vehicle_id and out_dir its own), participant
/// (a vehicle view with --vehicles) and waker.
using VehicleBody = std::function<int(const Options&, dds::Participant&, dds::Waker&)>;

/// Creates the participant and runs body(options, participant, waker); returns body's exit
/// code. With --vehicles N: one participant, a view of it per vehicle and body once per
/// vehicle, each in its own thread with its own waker (a stop of `waker` reaches them all;
/// uvms/dds/vehicle_host.hpp). A DDS set-up failure or an exception is one logged line and
/// exit 1. Everything body created is gone before the participant
/// (delete_contained_entities + delete_participant).
int runWithParticipant(const std::string& service, const Options& options, dds::Waker& waker,
                       const VehicleBody& body);

/// CLOCK_MONOTONIC now [ns].
std::int64_t monoNs();
/// Wall clock, seconds since the Unix epoch (for reports that overlay several processes).
double unixSeconds();
/// Sleeps until CLOCK_MONOTONIC reaches t_ns (clock_nanosleep TIMER_ABSTIME), in slices of
/// at most 100 ms so a stop request is noticed. False when stopped first.
bool sleepUntil(std::int64_t t_ns, const dds::Waker& waker);

/// Median / 99th percentile / max of a set of values [us].
struct Percentiles {
  std::uint64_t count = 0;
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};
nlohmann::json toJson(const Percentiles& p);

/// Samples of one loop quantity [us]: the whole run in constant memory (a LogHistogram:
/// count and max exact, p50/p99 within 0.8 %) plus the current telemetry window (exact, up
/// to its preallocated capacity). add() never allocates.
class SampleSet {
 public:
  explicit SampleSet(std::size_t window_capacity = 16384);
  void add(double us);
  /// Percentiles of the current window, then starts a new window (no allocation).
  Percentiles takeWindow();
  /// Percentiles of the whole run.
  Percentiles run() const;

 private:
  stats::LogHistogram run_;
  std::vector<double> window_;
  std::size_t window_size_ = 0;
};

/// Loop counters reported in LoopStats and the stats file.
struct LoopCounters {
  std::uint64_t steps = 0;
  std::uint64_t late = 0;
  std::uint64_t missing = 0;
  std::uint64_t deadline_misses = 0;
};

/// LoopStats once per second and Heartbeat at 4 Hz, both written from the service loop.
class Telemetry {
 public:
  Telemetry(dds::Participant& participant, const std::string& service, std::uint32_t vehicle_id);
  /// Publishes whatever is due at now_ns. jitter/latency may be null (not measured).
  void poll(std::int64_t now_ns, std::uint64_t step, const LoopCounters& counters,
            SampleSet* jitter, SampleSet* latency);
  void setState(::uvms::ServiceState state) { state_ = state; }
  /// Publishes a final LoopStats window and a STOPPING heartbeat.
  void finish(std::uint64_t step, const LoopCounters& counters, SampleSet* jitter,
              SampleSet* latency);

 private:
  void publishStats(const LoopCounters& counters, SampleSet* jitter, SampleSet* latency);
  void publishHeartbeat(std::int64_t now_ns, std::uint64_t step);

  dds::Writer<::uvms::LoopStats> stats_writer_;
  dds::Writer<::uvms::Heartbeat> heartbeat_writer_;
  ::uvms::LoopStats stats_;
  ::uvms::Heartbeat beat_;
  ::uvms::ServiceState state_ = ::uvms::SERVICE_STARTING;
  std::int64_t next_stats_ns_ = 0;
  std::int64_t next_beat_ns_ = 0;
};

/// Writes <out_dir>/<service>.stats.json atomically (creating out_dir). Logs and returns
/// false on failure.
bool writeStatsFile(const Options& options, const std::string& service, nlohmann::json body);

/// Polls conditions until all hold, a stop is requested or timeout passes. Returns the
/// names of those still false (empty = all ready).
std::vector<std::string> waitReady(
    const std::vector<std::pair<std::string, std::function<bool()>>>& conditions,
    double timeout_s, const dds::Waker& waker);

/// A reader whose listener takes every sample into a bounded FIFO together with its
/// CLOCK_MONOTONIC arrival time, then notifies the waker. Same back-pressure rule and the
/// same locking as dds::Reader: Fast DDS calls the listener under its own reader lock, so
/// the lock order is DDS lock -> mutex_, and refill() never holds mutex_ across a take.
/// With overwrite, a full FIFO drops its oldest sample instead: for streams where only the
/// newest matters, so a reader that is not being served never throttles the writer.
template <class T>
class StampedReader {
 public:
  StampedReader(dds::Participant& participant, const dds::TopicSpec& spec, std::size_t capacity,
                dds::Waker* waker, bool overwrite = false)
      : participant_(participant),
        topic_(spec.name),
        fifo_(capacity),
        overwrite_(overwrite),
        waker_(waker),
        listener_(*this) {
    auto* reader =
        dds::detail::create_reader(participant, participant.topic<T>(spec), spec, nullptr, &listener_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      reader_ = reader;
      pending_ = true;  // samples may have arrived before reader_ was set
    }
    refill();
  }
  ~StampedReader() { dds::detail::delete_reader(participant_, reader_); }
  StampedReader(const StampedReader&) = delete;
  StampedReader& operator=(const StampedReader&) = delete;

  /// Oldest queued sample and its arrival time [ns, CLOCK_MONOTONIC]; false if none.
  bool pop(T& out, std::int64_t& arrival_ns) {
    if (popLocked(out, arrival_ns)) {
      refill();
      return true;
    }
    // Empty: look into DDS ourselves now and then (dds::detail::MissedNotificationPoll).
    if (!pollIfDue()) return false;
    if (!popLocked(out, arrival_ns)) return false;
    refill();
    return true;
  }
  /// FIFO empty: takes what the DDS reader holds that no listener call stored (at most
  /// every 50 ms). pop() does this itself; a loop that waits on queued() calls it.
  void pollMissed() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!fifo_.empty()) return;
    }
    (void)pollIfDue();
  }
  std::size_t queued() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return fifo_.size();
  }
  std::uint64_t received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  int matched() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }

 private:
  struct Item {
    T sample;
    std::int64_t arrival_ns = 0;
  };
  class Listener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    explicit Listener(StampedReader& owner) : owner_(owner) {}
    void on_data_available(eprosima::fastdds::dds::DataReader*) override {
      bool stored = false;
      {
        std::lock_guard<std::mutex> lock(owner_.mutex_);
        if (owner_.refilling_)
          owner_.pending_ = true;  // the refilling thread takes it, keeping the order
        else
          stored = owner_.takeAvailableLocked();
      }
      if (stored && owner_.waker_ != nullptr) owner_.waker_->notify();
    }

   private:
    StampedReader& owner_;
  };

  // The poll of pop()/pollMissed(); false when not due (nothing looked at).
  bool pollIfDue() {
    if (!poll_.due()) return false;
    std::uint64_t before = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      before = received_;
      pending_ = true;
    }
    refill();
    std::uint64_t polled = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (received_ > before) polled = ++polled_;
    }
    if (polled > 0) dds::detail::note_polled(topic_, polled);
    return true;
  }

  bool popLocked(T& out, std::int64_t& arrival_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (fifo_.empty()) return false;
    const Item* front = fifo_.front();
    out = front->sample;
    arrival_ns = front->arrival_ns;
    fifo_.pop(popped_);
    return true;
  }

  void storeLocked(const T& sample) {
    if (fifo_.full()) {  // only in overwrite mode
      fifo_.pop(popped_);
      ++overwritten_;
    }
    scratch_.sample = sample;
    scratch_.arrival_ns = monoNs();
    fifo_.push(scratch_);
    ++received_;
  }

  bool takeAvailableLocked() {
    if (reader_ == nullptr) {
      pending_ = true;
      return false;
    }
    bool stored = false;
    while (overwrite_ || !fifo_.full()) {
      eprosima::fastdds::dds::SampleInfo info;
      if (reader_->take_next_sample(&take_scratch_, &info) !=
          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        return stored;
      if (!info.valid_data) continue;
      storeLocked(take_scratch_);
      stored = true;
    }
    pending_ = true;  // full: more may be waiting in DDS
    return stored;
  }

  void refill() {
    bool stored = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!pending_ || refilling_ || reader_ == nullptr || (!overwrite_ && fifo_.full())) return;
      refilling_ = true;
      pending_ = false;
    }
    for (;;) {
      eprosima::fastdds::dds::SampleInfo info;
      const bool got = reader_->take_next_sample(&refill_scratch_, &info) ==
                       eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
      std::lock_guard<std::mutex> lock(mutex_);
      if (got) {
        if (info.valid_data) {
          storeLocked(refill_scratch_);
          stored = true;
        }
        if (overwrite_ || !fifo_.full()) continue;
        pending_ = true;  // full again: the next pop() resumes
      } else if (pending_) {
        pending_ = false;  // data arrived while refilling: once more
        continue;
      }
      refilling_ = false;
      break;
    }
    if (stored && waker_ != nullptr) waker_->notify();
  }

  dds::Participant& participant_;
  const char* topic_;
  dds::detail::MissedNotificationPoll poll_;  // service thread only (pop)
  std::uint64_t polled_ = 0;          // polls that found samples (under mutex_)
  mutable std::mutex mutex_;
  dds::BoundedFifo<Item> fifo_;
  bool overwrite_;
  std::uint64_t overwritten_ = 0;
  Item scratch_;
  Item popped_;
  T take_scratch_;
  T refill_scratch_;
  bool pending_ = false;
  bool refilling_ = false;
  std::uint64_t received_ = 0;
  dds::Waker* waker_;
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

/// Samples indexed by step in a fixed ring: holds steps that arrived ahead of the one the
/// loop is waiting for. Allocates only at construction.
template <class T>
class StepBuffer {
 public:
  explicit StepBuffer(std::size_t capacity) : slots_(capacity) {}
  std::size_t capacity() const { return slots_.size(); }
  /// Stores sample for step (replacing an older occupant). False if step >= base + capacity
  /// (too far ahead of the step base the caller is at).
  bool put(std::uint64_t base, std::uint64_t step, const T& sample) {
    if (step >= base + slots_.size()) return false;
    Slot& s = slots_[step % slots_.size()];
    s.step = step;
    s.valid = true;
    s.sample = sample;
    return true;
  }
  /// Takes the sample of exactly this step, if held.
  bool take(std::uint64_t step, T& out) {
    Slot& s = slots_[step % slots_.size()];
    if (!s.valid || s.step != step) return false;
    s.valid = false;
    out = s.sample;
    return true;
  }
  bool has(std::uint64_t step) const {
    const Slot& s = slots_[step % slots_.size()];
    return s.valid && s.step == step;
  }

 private:
  struct Slot {
    std::uint64_t step = 0;
    bool valid = false;
    T sample;
  };
  std::vector<Slot> slots_;
};

/// Follows the PlantState stream of one vehicle for the services that publish ahead of it
/// (reference, disturbance): the newest step seen and when it arrived.
class StateFollower {
 public:
  StateFollower(dds::Participant& participant, std::uint32_t vehicle_id, dds::Waker* waker)
      : reader_(participant, dds::kPlantStateTopic, 64, waker, true), vehicle_id_(vehicle_id) {}
  /// Takes every queued state; true if the newest step advanced.
  bool update() {
    bool advanced = false;
    std::int64_t arrival = 0;
    while (reader_.pop(scratch_, arrival)) {
      if (scratch_.vehicle_id() != vehicle_id_) continue;
      if (!seen_ || scratch_.step() > newest_) {
        newest_ = scratch_.step();
        arrival_ns_ = arrival;
        seen_ = true;
        advanced = true;
      }
    }
    return advanced;
  }
  bool seen() const { return seen_; }
  std::uint64_t newest() const { return newest_; }
  std::int64_t newestArrivalNs() const { return arrival_ns_; }
  std::size_t queued() const { return reader_.queued(); }
  std::uint64_t received() const { return reader_.received(); }
  int matched() const { return reader_.matched(); }

 private:
  StampedReader<::uvms::PlantState> reader_;
  std::uint32_t vehicle_id_;
  ::uvms::PlantState scratch_;
  bool seen_ = false;
  std::uint64_t newest_ = 0;
  std::int64_t arrival_ns_ = 0;
};

/// Real-time runs publish at most this far ahead of the newest state [s].
inline constexpr double kRealtimeAheadS = 0.008;

/// The loop of a service whose samples are pure functions of the step (reference,
/// disturbance): Sample(k) for every k <= j + ahead, j = newest PlantState step (0..ahead at
/// start), taken ahead / 2 states at a time. Lockstep: ahead = lookahead; realtime: the
/// steps of kRealtimeAheadS at the loop rate, within 1..lookahead (8 at 1 kHz, 1 at 100 Hz).
/// Ends on PlantState(N) or a stop request, then writes <service>.stats.json.
class AheadPublisher {
 public:
  struct Hooks {
    std::function<void(std::uint64_t)> publish;  ///< writes the sample of step k
    std::function<int()> matched;                ///< readers matched on the output topic
    std::function<bool()> pending;               ///< other input waiting (may be empty)
    std::function<void()> service;               ///< handles that input (may be empty)
    std::function<void(nlohmann::json&)> stats;  ///< adds service-specific stats
  };
  AheadPublisher(const Options& options, const sim::Scenario& scenario,
                 dds::Participant& participant, dds::Waker& waker, std::string service,
                 std::string output_topic, std::uint64_t lookahead, int settle_ms);
  int run(const Hooks& hooks);
  /// First step not yet published: where a change takes effect.
  std::uint64_t nextStep() const { return next_; }
  /// Newest PlantState step seen (0 before any).
  std::uint64_t stateStep() const { return follower_.seen() ? follower_.newest() : 0; }

 private:
  void publishThrough(std::uint64_t last, const Hooks& hooks);

  const Options& options_;
  std::string service_;
  std::string output_topic_;
  std::uint64_t lookahead_;
  int settle_ms_;
  std::uint64_t n_steps_;
  dds::Waker& waker_;
  StateFollower follower_;
  Telemetry telemetry_;
  std::uint64_t next_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t republished_ = 0;
  std::uint64_t waits_ = 0;
  LoopCounters counters_;
  SampleSet latency_;  ///< PlantState j arrived -> samples through j + W written [us]
  dds::PlantGoneWatch plant_gone_;
};

}  // namespace uvms::services
