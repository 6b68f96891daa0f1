#pragma once
/// @file When a service may end a run whose end marker never came.
#include <chrono>
#include <cstdint>

namespace uvms::runtime {

/// A run ends on PlantState(N), the plant's end marker. It can fail to arrive: the plant
/// waits only a bounded time for its readers' acknowledgements before deleting its writer
/// (a reader starved or flooded for longer loses it), or the plant dies after its last
/// step. A service that has already done its part of the last step (N - 1) and then sees no
/// PlantState writer for `grace` knows no state can follow, and ends instead of waiting
/// for ever. Before the last step an absent plant means a restart may come: keep waiting.
class PlantGoneWatch {
 public:
  using Clock = std::chrono::steady_clock;
  explicit PlantGoneWatch(Clock::duration grace = std::chrono::seconds(2)) : grace_(grace) {}

  /// last_step_done: this service finished step N - 1. state_writers: PlantState writers
  /// matched now. True once both held (no writer, last step done) for grace without a break.
  bool update(bool last_step_done, int state_writers, Clock::time_point now) {
    if (!last_step_done || state_writers > 0) {
      absent_ = false;
      return false;
    }
    if (!absent_) {
      absent_ = true;
      since_ = now;
    }
    return now - since_ >= grace_;
  }
  Clock::duration grace() const { return grace_; }

 private:
  Clock::duration grace_;
  bool absent_ = false;
  Clock::time_point since_{};
};

}  // namespace uvms::runtime
