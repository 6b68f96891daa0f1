#pragma once
/// @file Recording one vehicle's streams into the in-process CSV format: when a recording
/// ends (RecordingEnd, shared by uvms-recorder and `uvmsctl record`), and the queue-mode
/// Recorder that `uvmsctl record` runs in its own thread. uvms-recorder feeds the same
/// StepJoiner from the runtime's event loop instead (tools/recorder/main.cpp).
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

#include <uvms/recording/joiner.hpp>
#include <uvms/runtime/endpoints.hpp>

namespace uvms::recording {

struct RecorderOptions {
  std::uint32_t vehicle_id = 0;  ///< only this vehicle's samples are recorded
  JoinOptions join;
  /// Wall-clock limit (real-time --duration), counted from the first row written: a tool
  /// joining a busy loop discovers its writers one by one over seconds, and a row needs
  /// every stream. Without a row first_state_timeout (else the duration) after the first
  /// state it ends with none. Zero = none.
  std::chrono::milliseconds duration{0};
  /// Give up when no plant state arrived this long after the start; zero = wait for ever.
  std::chrono::milliseconds first_state_timeout{0};
  /// After PlantState(N), how long without any new sample to wait for the parts still
  /// missing before writing those rows as they are.
  std::chrono::milliseconds finish_grace{3000};
};

/// When a recording is over, from what it was fed (no DDS, no clock reads).
class RecordingEnd {
 public:
  enum class State { kRunning, kComplete, kIncomplete, kNoState };
  explicit RecordingEnd(const RecorderOptions& options) : options_(options) {}
  void start(std::int64_t now_ns) { start_ns_ = now_ns; }
  /// Samples were fed at now (a state among them: `state`).
  void fed(bool state, std::int64_t now_ns);
  /// The decision at now; writes the "rows still incomplete" warning once.
  State check(const StepJoiner& joiner, std::int64_t now_ns);

 private:
  RecorderOptions options_;
  std::int64_t start_ns_ = 0;
  std::int64_t first_state_ns_ = 0;
  std::int64_t first_row_ns_ = 0;
  std::int64_t last_fed_ns_ = 0;
};

struct RecordResult {
  bool complete = false;   ///< lockstep: every row and the final state; real time: duration/end
  bool stopped = false;    ///< ended by a stop request
  bool no_state = false;   ///< no plant state arrived within first_state_timeout
  JoinCounters join;
  std::uint64_t received[6] = {0, 0, 0, 0, 0, 0};  ///< state, ref, cmd, comp, dist, status
  ::uvms::Mode last_mode = ::uvms::MODE_MPC;
  std::uint32_t switch_count = 0;
  double wall_seconds = 0.0;
};

/// Records one vehicle into a sink from queue-mode readers (a tool's own thread).
class Recorder {
 public:
  Recorder(runtime::Participant& participant, runtime::Waker& waker, const RecorderOptions& options,
           sim::SampleSink& sink);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Until the recording ends or waker.stopRequested().
  RecordResult run();

 private:
  struct Streams;
  runtime::Waker& waker_;
  RecorderOptions options_;
  StepJoiner joiner_;
  std::unique_ptr<Streams> streams_;
};

}  // namespace uvms::recording
