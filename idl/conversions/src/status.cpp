#include <uvms/conversions/status.hpp>

#include <algorithm>

#include <uvms/control/rmpf.hpp>

namespace uvms::conversions {

double modeWeight(::uvms::Mode mode) { return mode == ::uvms::MODE_RMPF ? 1.0 : 0.0; }

std::optional<runtime::Reject> StatusTracker::absorb(const ::uvms::SupervisorStatus& s) {
  if (any_ && (s.step() < last_step_ || s.switch_step() < last_switch_)) return runtime::Reject::kStale;
  // A ramp other than the newest one known comes with a new switch: its count grows.
  if (any_ && s.switch_step() != last_switch_ && s.switch_count() <= last_count_) return runtime::Reject::kOutOfRange;
  last_step_ = s.step();
  last_switch_ = s.switch_step();
  ++absorbed_;
  // One status carries its ramp and the one before; a jump of more than two switches
  // means a ramp in between was never seen.
  if (any_ && s.switch_count() > last_count_ + 2) ++missed_;
  last_count_ = std::max(last_count_, static_cast<std::uint64_t>(s.switch_count()));
  const long prev_start = static_cast<long>(s.prev_switch_step());
  const long start = static_cast<long>(s.switch_step());
  history_.add(prev_start,
               rmpf::BlendRamp{s.prev_blend_from(), s.prev_blend_to(), prev_start, static_cast<long>(s.prev_blend_steps())},
               static_cast<int>(s.previous_mode()));
  history_.add(start, rmpf::BlendRamp{s.blend_from(), s.blend_to(), start, static_cast<long>(s.blend_steps())},
               static_cast<int>(s.mode()));
  valid_through_ = std::max(valid_through_, s.valid_through_step());
  any_ = true;
  return std::nullopt;
}

}  // namespace uvms::conversions
