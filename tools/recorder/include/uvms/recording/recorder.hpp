#pragma once
/// @file The DDS side of recording: readers for the six topics, a loop that feeds the
/// StepJoiner (with back-pressure: a sample beyond the join window is held, not dropped)
/// and stops at the end of the run, on a stop request or after a wall-clock duration.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

#include <uvms/dds/participant.hpp>
#include <uvms/recording/joiner.hpp>

namespace uvms::recording {

struct RecorderOptions {
  std::uint32_t vehicle_id = 0;  ///< only this vehicle's samples are recorded
  JoinOptions join;
  /// Wall-clock limit (realtime `--duration`), counted from the first plant state received
  /// (discovery of a busy loop can take seconds, and a short recording must not be spent on
  /// it); zero = none.
  std::chrono::milliseconds duration{0};
  /// Give up when no plant state arrived this long after run() started; zero = wait for ever.
  std::chrono::milliseconds first_state_timeout{0};
  /// After PlantState(N), how long without any new sample to wait for parts still missing
  /// before writing them as they are.
  std::chrono::milliseconds finish_grace{3000};
  /// Per-topic reader FIFO: the recorder is the consumer most likely to fall behind, so
  /// twice the services' (dds::kLockstepFifo explains why the DDS history must not fill).
  std::size_t fifo_capacity = 2 * dds::kLockstepFifo;
  /// While samples flow, take them in batches: wait up to batch_wait, or until batch_samples
  /// are queued, before feeding the joiner. The recorder is on no loop's critical path, and
  /// a thread wake-up per sample (five per step) cost the control loop's processes CPU time
  /// on a 2-core machine. Both far below what the FIFOs hold.
  std::chrono::microseconds batch_wait{5000};
  std::size_t batch_samples = 64;
  /// Called once from run() when the reference, command, compensation, disturbance and
  /// status readers each matched a writer. The lockstep topics are VOLATILE: a launcher
  /// starts the plant (which starts the loop) only after this, so no step-0 sample is
  /// written before the recorder can receive it.
  std::function<void()> on_writers_matched;
};

struct RecordResult {
  bool complete = false;   ///< lockstep: every row and the final state; realtime: duration/end
  bool stopped = false;    ///< ended by a stop request
  bool no_state = false;   ///< ended by first_state_timeout: no plant state arrived
  JoinCounters join;
  std::uint64_t received[6] = {0, 0, 0, 0, 0, 0};  ///< state, ref, cmd, comp, dist, status
  std::uint64_t status_updates = 0;
  ::uvms::Mode last_mode = ::uvms::MODE_MPC;
  std::uint32_t switch_count = 0;
  double wall_seconds = 0.0;
};

/// Records one vehicle of one domain into a sink (e.g. uvms::io::CsvWriter).
class Recorder {
 public:
  /// Creates the readers (the waker is notified by every one of them).
  Recorder(dds::Participant& participant, dds::Waker& waker, const RecorderOptions& options,
           sim::SampleSink& sink);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Until the run is complete, waker.stop_requested(), or the duration passed.
  RecordResult run();

 private:
  struct Streams;
  dds::Waker& waker_;
  RecorderOptions options_;
  StepJoiner joiner_;
  std::unique_ptr<Streams> streams_;
};

}  // namespace uvms::recording
