#pragma once
// Values both smoke processes agree on, a deterministic function of (vehicle, step), so the
// subscriber can check every field without hard-coding results.
#include <cstdint>

#include "uvms.h"

namespace smoke {

inline void fillState(std::uint32_t vehicle, std::uint64_t step, uvms::PlantState& s) {
  const double k = static_cast<double>(step);
  s.vehicle_id(vehicle);
  s.step(step);
  s.t(0.01 * k);
  s.q({1.0 + k, -2.0 * k, 0.125 * k, -0.5 + k / 3.0});
  s.qd({k / 7.0, 1e-9 * k, -k, 42.0});
}

inline void fillStatus(std::uint32_t vehicle, uvms::SupervisorStatus& s) {
  s.vehicle_id(vehicle);
  s.mode(uvms::MODE_RMPF);
  s.previous_mode(uvms::MODE_MPC);
  s.switch_step(1234);
  s.blend_steps(50);
  s.step(1300);
  s.t(13.0);
  s.switch_count(3);
  s.reason("smoke: late joiner");
}

}  // namespace smoke
