#pragma once
/// @file One vehicle of a service process: its declared inputs, its outputs and the hooks
/// the process calls. Every hook runs with the vehicle's own lock held, in whichever thread
/// the process runs it: a DDS thread for a sample (the critical path runs there, without
/// waking another thread), the loop thread for time (ticks, deadlines, telemetry).
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/inputs.hpp>
#include <uvms/runtime/stats.hpp>

#include "uvms.h"

namespace uvms::runtime {

class Process;

/// What a vehicle reports in its Heartbeat (4 Hz) and LoopStats (1 Hz).
struct LoopTelemetry {
  std::uint64_t step = 0;  ///< last step completed
  std::uint64_t steps = 0;
  std::uint64_t late = 0;
  std::uint64_t missing = 0;
  std::uint64_t deadline_misses = 0;
  SampleSet* latency = nullptr;  ///< input received -> output written (not owned; may be null)
  SampleSet* jitter = nullptr;   ///< |period - nominal| (not owned; may be null)
  ::uvms::ServiceState state = ::uvms::SERVICE_STARTING;
  std::string detail;
};

class OutputBase {
 public:
  virtual ~OutputBase() = default;
  virtual bool pending() const = 0;
  /// Loop thread, without the vehicle's lock: writes what is pending (a lossless writer
  /// retries until accepted or stop). True when nothing is pending any more.
  virtual bool flushPending() = 0;
  /// Samples its guard refused to send (non-finite or invalid values).
  virtual std::uint64_t withheld() const = 0;
  virtual const char* topic() const = 0;
};

class Vehicle {
 public:
  Vehicle(Process& process, std::size_t index);
  virtual ~Vehicle() = default;
  Vehicle(const Vehicle&) = delete;
  Vehicle& operator=(const Vehicle&) = delete;

  std::uint32_t id() const { return id_; }
  std::size_t index() const { return index_; }
  Process& process() const { return process_; }

  /// Once, in the loop thread, when the process starts its loop.
  virtual void start(std::int64_t) {}
  /// After `input` accepted a sample (its last() is that sample).
  virtual void onSample(InputBase& input, std::int64_t now) = 0;
  /// When a wake asked for by wakeAt() is due (loop thread); also after a deferred output
  /// went out.
  virtual void onWake(std::int64_t) {}
  /// Real-time ticker k (Process::startTicker), at time tick [ns] (loop thread).
  virtual void tick(std::uint64_t, std::int64_t, std::int64_t) {}
  /// The vehicle did its part of the last step and waits only for PlantState(N).
  virtual bool awaitingFinalState() const { return false; }
  /// The plant left without PlantState(N): end (counted as final_state_missing).
  virtual void plantGone() {}
  /// The needed inputs the vehicle still waits for ("" when none), for "still waiting" lines.
  virtual std::string waitingFor() const { return ""; }
  /// Its outputs (the stats file counts what each withheld).
  const std::vector<OutputBase*>& outputs() const { return outputs_; }
  /// Lockstep: inputs whose step 0 the vehicle must hold before its process subscribes to
  /// PlantState (Process::waitReady): streams written ahead of the clock that it integrates
  /// from step 0. A writer drops acknowledged samples once its history is full, so a reader
  /// matched after the plant moved on would wait for step 0 for ever.
  const std::vector<const InputBase*>& startInputs() const { return start_inputs_; }
  /// Service-specific entries of <service>.stats.json.
  virtual void stats(nlohmann::json&) const {}
  /// Last call, after the loop (the vehicle's outputs still exist).
  virtual void finish() {}

  bool done() const { return done_.load(); }
  bool blocked() const;
  LoopTelemetry& telemetry() { return telemetry_; }
  std::uint64_t progress() const { return progress_.load(std::memory_order_relaxed); }
  /// " v3" in a process serving several vehicles, "" otherwise.
  const char* logTag() const { return tag_.c_str(); }
  std::mutex& mutex() { return mutex_; }

 protected:
  /// Ask for onWake() at t [ns, monotonic] (the earliest request wins until it is due).
  void wakeAt(std::int64_t t);
  void markDone() { done_.store(true); }
  void needAtStart(const InputBase& input) { start_inputs_.push_back(&input); }
  /// A step (or output) completed: the stuck report re-arms.
  void progressed() { progress_.fetch_add(1, std::memory_order_relaxed); }
  LoopTelemetry telemetry_;

 private:
  friend class Process;
  template <class T>
  friend class Output;
  Process& process_;
  std::size_t index_;
  std::uint32_t id_;
  std::string tag_;
  std::mutex mutex_;
  std::atomic<bool> done_{false};
  std::atomic<std::uint64_t> progress_{0};
  std::atomic<std::int64_t> due_{0};
  std::vector<OutputBase*> outputs_;
  std::vector<const InputBase*> start_inputs_;
  bool deferred_ = false;  // under mutex_: queued for the loop thread's flush
};

/// A vehicle's view of a process writer. write() never waits: a lockstep (lossless) sample
/// that Fast DDS refuses is kept, with those the vehicle writes after it (in order, up to a
/// batch), and written by the loop thread without the vehicle's lock (waiting for the
/// acknowledgements a DDS thread must receive); the vehicle runs no step until then. Real
/// time: a refused sample is dropped and counted.
template <class T>
class Output final : public OutputBase {
 public:
  /// Samples kept at most while refused: a step writes one, a batch ahead at most 48.
  static constexpr std::size_t kHeld = 64;
  /// guard: the rule set every sample must pass to be sent (the type's rules: nothing
  /// non-finite ever leaves a service); a refused one is counted and never sent.
  Output(Vehicle& vehicle, Writer<T>& writer, Rules<T> guard)
      : vehicle_(vehicle), writer_(writer), guard_(std::move(guard)), held_(kHeld) {
    vehicle.outputs_.push_back(this);
  }
  bool write(const T& sample);
  std::uint64_t withheld() const override { return withheld_; }
  const char* topic() const override { return writer_.spec().name; }
  bool pending() const override { return !held_.empty(); }
  bool flushPending() override;
  std::uint64_t written() const { return written_; }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t deferred() const { return deferred_; }
  Writer<T>& writer() { return writer_; }

 private:
  Vehicle& vehicle_;
  Writer<T>& writer_;
  Rules<T> guard_;
  std::uint64_t withheld_ = 0;
  BoundedFifo<T> held_;  // under the vehicle's lock; storage allocated once
  T front_{};
  std::uint64_t written_ = 0;
  std::uint64_t dropped_ = 0;
  std::uint64_t deferred_ = 0;
};

}  // namespace uvms::runtime
