#pragma once
/// @file What a SupervisorStatus means to the control services: the ramps in force by
/// step (bitwise the in-process runner's w(k), sim/mode_schedule.hpp), how far ahead they
/// are promised, and the reference HOLD freezes.
#include <cstdint>
#include <optional>

#include <uvms/control/types.hpp>
#include <uvms/runtime/inputs.hpp>
#include <uvms/sim/mode_schedule.hpp>

#include "uvms.h"

namespace uvms::conversions {

/// Weight of an IDL mode: MPC 0, RMPF 1, HOLD 0.
double modeWeight(::uvms::Mode mode);

/// Consumer side of SupervisorStatus: the ramps learnt (also from each status's previous
/// ramp, so one missed status loses nothing), the lockstep horizon, w(k) and mode(k).
/// It is the fold of the status input (runtime::FoldInput): absorb, has, any, newest.
class StatusTracker {
 public:
  /// Folds s in; refuses (changing nothing) a status older than the newest one folded, one
  /// whose ramp starts before the newest ramp known (a forged past: history rewritten), or a
  /// new ramp without a new switch count.
  std::optional<runtime::Reject> absorb(const ::uvms::SupervisorStatus& s);
  bool any() const { return any_; }
  /// Lockstep: has the supervisor promised the ramps for step k?
  bool has(std::uint64_t k) const { return any_ && valid_through_ >= k; }
  std::int64_t newest() const { return any_ ? static_cast<std::int64_t>(valid_through_) : -1; }
  double weight(std::uint64_t k) const { return history_.weight(static_cast<long>(k)); }
  ::uvms::Mode mode(std::uint64_t k) const { return static_cast<::uvms::Mode>(history_.tag(static_cast<long>(k))); }
  /// Start step of the ramp (switch) in force at k.
  std::uint64_t modeStart(std::uint64_t k) const {
    return static_cast<std::uint64_t>(history_.start(static_cast<long>(k)));
  }
  void prune(std::uint64_t k) { history_.prune(static_cast<long>(k)); }
  /// Statuses that skipped more switches than they describe: some ramp was never seen.
  std::uint64_t missedRamps() const { return missed_; }
  std::uint64_t absorbed() const { return absorbed_; }

 private:
  sim::RampHistory history_;
  bool any_ = false;
  std::uint64_t valid_through_ = 0;
  std::uint64_t missed_ = 0;
  std::uint64_t absorbed_ = 0;
  std::uint64_t last_count_ = 0;
  std::uint64_t last_step_ = 0;
  std::uint64_t last_switch_ = 0;
};

/// HOLD: the reference frozen at the position of the switch step, zero velocity and
/// acceleration: the position of the first reference seen at or after the switch step of
/// each HOLD episode.
class HoldReference {
 public:
  /// The reference to control with at step k given the mode in force.
  const control::Reference& apply(::uvms::Mode mode, std::uint64_t hold_start, const control::Reference& r) {
    if (mode != ::uvms::MODE_HOLD) {
      active_ = false;
      return r;
    }
    if (!active_ || start_ != hold_start) {
      active_ = true;
      start_ = hold_start;
      held_.q = r.q;
      held_.qd.setZero();
      held_.qdd.setZero();
    }
    return held_;
  }

 private:
  bool active_ = false;
  std::uint64_t start_ = 0;
  control::Reference held_;
};

}  // namespace uvms::conversions
