#pragma once
/// @file The rule set of each IDL type a service reads: what makes a sample unusable
/// whatever the reader's state (non-finite values, values outside the physical ranges of the
/// scenario, enum values that do not exist). The reader adds its own step window
/// (runtime::StepWindow). A refused sample changes nothing and is counted by reason.
#include <optional>

#include <uvms/runtime/inputs.hpp>
#include <uvms/sim/scenario.hpp>

#include "uvms.h"

namespace uvms::conversions {

using runtime::Reject;

/// The physical ranges of one scenario (docs/reliability.md, "Ranges"). Default: no bound
/// beyond finiteness.
struct Limits {
  /// |qd_i|: twice the terminal speed under full thrust plus the largest disturbance
  /// against the plant's quadratic drag, sqrt((actuator + disturbance limit) / F), and at
  /// least twice the reference's fastest speed [m/s, m/s, rad/s, rad/s].
  plant::Vec4 speed = plant::Vec4::Constant(kUnbounded);
  /// |q_i - q0_i|: what that speed covers in the run's duration, and at least twice the
  /// reference's largest excursion [m, m, rad, rad].
  plant::Vec4 position = plant::Vec4::Constant(kUnbounded);
  plant::Vec4 initial = plant::Vec4::Zero();  ///< q0
  /// |tau_applied_i|: the actuator limit (the plant saturates every command to it).
  plant::Vec4 actuator = plant::Vec4::Constant(kUnbounded);
  /// |delta_est_i|, |u_fuzzy_i|, |total_i|: twice what the actuators and the largest
  /// disturbance can exert together; a larger estimate is no estimate of a force.
  plant::Vec4 force = plant::Vec4::Constant(kUnbounded);
  static constexpr double kUnbounded = 1e300;
};
Limits limitsOf(const sim::Scenario& scenario);

std::optional<Reject> check(const ::uvms::PlantState& s, const Limits& l = Limits{});
std::optional<Reject> check(const ::uvms::Reference& s, const Limits& l = Limits{});
std::optional<Reject> check(const ::uvms::Compensation& s, const Limits& l = Limits{});
/// A finite command of any size is valid: the plant saturates it to the actuator limit.
std::optional<Reject> check(const ::uvms::ActuatorCommand& s, const Limits& l = Limits{});
/// A finite force of any size is valid: the plant saturates it to the disturbance limit.
std::optional<Reject> check(const ::uvms::DisturbanceApplied& s, const Limits& l = Limits{});
/// Modes that exist, weights in [0, 1] matching their modes, ramps in order.
std::optional<Reject> check(const ::uvms::SupervisorStatus& s, const Limits& l = Limits{});

/// check() of T as a runtime rule set.
template <class T>
runtime::Rules<T> rules(const Limits& limits = Limits{}) {
  return [limits](const T& s) { return check(s, limits); };
}

}  // namespace uvms::conversions
