#pragma once
/// @file How a mode plan becomes the blend weight w(k): the one computation shared by the
/// in-process runner and the distributed supervisor/controllers, so both produce bitwise
/// the same w(k) sequence (same step rounding, same ramp).
#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include <uvms/control/rmpf.hpp>
#include <uvms/sim/scenario.hpp>

namespace uvms::sim {

/// A step no run reaches: what a time too far in the future (or not finite) maps to.
inline constexpr long kNeverStep = std::numeric_limits<long>::max();

/// Step index of a simulation time [s]: lround(time / dt), saturated so no time overflows:
/// beyond the range of long (or NaN, +inf) gives kNeverStep, below it the lowest long.
long stepOfTime(double time, double dt);

/// Ramp length [steps] of a blend time [s]: lround(blend_time / dt), saturated as stepOfTime.
long blendSteps(double blend_time, double dt);

/// Weight of a mode: MPC 0, RMPF 1.
inline double modeWeight(Mode mode) { return mode == Mode::kRmpf ? 1.0 : 0.0; }

/// Switch steps of a plan (same order as plan.switches). Throws std::invalid_argument
/// unless the times are finite, >= 0 and non-decreasing.
std::vector<long> planSwitchSteps(const ModePlan& plan, double dt);

/// The ramp in force after switching to weight `target` at `step`, given the ramp in force
/// before: at step 0 the weight is set at once; later it ramps linearly from the weight in
/// force at `step` over blend_steps steps.
rmpf::BlendRamp rampAfterSwitch(const rmpf::BlendRamp& current, long step, double target,
                                long blend_steps);

/// The ramps a consumer of the supervisor's status has learnt, by start step, so w(k) is
/// right for every step k it still has to process (a lagging consumer needs older ramps).
/// Fixed capacity, allocates nothing. Before any ramp: weight 0 (MPC), tag 0.
class RampHistory {
 public:
  static constexpr std::size_t kCapacity = 32;
  /// Records that from `start` on, `ramp` is in force (tag: e.g. the mode). A ramp with the
  /// same start as the newest replaces it; one with an older start than the newest is
  /// ignored (already known). Returns false when ignored.
  bool add(long start, const rmpf::BlendRamp& ramp, int tag);
  /// w(k) of the newest ramp with start <= k (the oldest known ramp's `from` before it).
  double weight(long k) const;
  /// Tag and start step of the ramp in force at k (tag 0, start 0 if none).
  int tag(long k) const;
  long start(long k) const;
  /// Forgets ramps no step >= k can need (keeps the one in force at k).
  void prune(long k);
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  long newestStart() const;

 private:
  struct Entry {
    long start = 0;
    rmpf::BlendRamp ramp;
    int tag = 0;
  };
  const Entry* find(long k) const;
  std::array<Entry, kCapacity> entries_{};
  std::size_t size_ = 0;
};

}  // namespace uvms::sim
