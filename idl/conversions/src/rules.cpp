#include <uvms/conversions/rules.hpp>

#include <algorithm>
#include <cmath>

#include <uvms/conversions/conversions.hpp>
#include <uvms/sim/reference.hpp>

namespace uvms::conversions {

namespace {
bool finite(const std::array<double, 4>& a) { return toVec4(a).allFinite(); }
bool within(const std::array<double, 4>& a, const plant::Vec4& bound) {
  return (toVec4(a).cwiseAbs().array() <= bound.array()).all();
}
bool withinOf(const std::array<double, 4>& a, const plant::Vec4& centre, const plant::Vec4& bound) {
  return ((toVec4(a) - centre).cwiseAbs().array() <= bound.array()).all();
}
bool knownMode(::uvms::Mode m) {
  const auto v = static_cast<int>(m);
  return v >= static_cast<int>(::uvms::MODE_MPC) && v <= static_cast<int>(::uvms::MODE_HOLD);
}
bool unit(double w) { return w >= 0.0 && w <= 1.0; }
// The actuator limit plus a rounding margin: tau_applied is the saturated command itself.
constexpr double kLimitSlack = 1.0 + 1e-9;
}  // namespace

Limits limitsOf(const sim::Scenario& sc) {
  Limits l;
  l.initial = sc.initial.q;
  l.actuator = sc.safety.actuator_limit * kLimitSlack;
  l.force = 2.0 * (sc.safety.actuator_limit + sc.safety.disturbance_limit);
  // The reference's own extent: a legitimate reference always lies within the envelope.
  plant::Vec4 ref_q = plant::Vec4::Zero();
  plant::Vec4 ref_qd = plant::Vec4::Zero();
  control::Reference r;
  const long n = sc.steps();
  for (long k = 0; k <= n; ++k) {
    sc.reference.evaluate(static_cast<double>(k) * sc.dt, r);
    ref_q = ref_q.cwiseMax((r.q - sc.initial.q).cwiseAbs());
    ref_qd = ref_qd.cwiseMax(r.qd.cwiseAbs());
  }
  for (int i = 0; i < 4; ++i) {
    const double drag = sc.plant_options.drag ? sc.plant.drag[i] : 0.0;
    if (drag <= 0.0) continue;  // no terminal speed: finiteness only
    const double terminal = std::sqrt((sc.safety.actuator_limit[i] + sc.safety.disturbance_limit[i]) / drag);
    l.speed[i] = std::max(2.0 * terminal, 2.0 * ref_qd[i]);
    l.position[i] = std::max(l.speed[i] * sc.duration, 2.0 * ref_q[i]);
  }
  return l;
}

std::optional<Reject> check(const ::uvms::PlantState& s, const Limits& l) {
  if (!std::isfinite(s.t()) || !finite(s.q()) || !finite(s.qd()) || !finite(s.tau_applied()) ||
      !finite(s.tau_withheld()))
    return Reject::kNonFinite;
  if (!withinOf(s.q(), l.initial, l.position) || !within(s.qd(), l.speed) || !within(s.tau_applied(), l.actuator))
    return Reject::kOutOfRange;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::Reference& s, const Limits& l) {
  if (!std::isfinite(s.t()) || !finite(s.q()) || !finite(s.qd()) || !finite(s.qdd())) return Reject::kNonFinite;
  if (!withinOf(s.q(), l.initial, l.position) || !within(s.qd(), l.speed)) return Reject::kOutOfRange;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::Compensation& s, const Limits& l) {
  if (!std::isfinite(s.t()) || !finite(s.delta_est()) || !finite(s.rho()) || !finite(s.u_fuzzy()) ||
      !finite(s.total()) || !std::isfinite(s.weight()))
    return Reject::kNonFinite;
  if (!unit(s.weight()) || !within(s.delta_est(), l.force) || !within(s.u_fuzzy(), l.force) ||
      !within(s.total(), l.force))
    return Reject::kOutOfRange;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::ActuatorCommand& s, const Limits&) {
  if (!std::isfinite(s.t()) || !finite(s.tau()) || !finite(s.tau_mpc()) || !std::isfinite(s.weight()))
    return Reject::kNonFinite;
  if (!knownMode(s.mode()) || !unit(s.weight())) return Reject::kOutOfRange;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::DisturbanceApplied& s, const Limits&) {
  if (!std::isfinite(s.t()) || !finite(s.force())) return Reject::kNonFinite;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::SupervisorStatus& s, const Limits&) {
  if (!std::isfinite(s.t()) || !std::isfinite(s.blend_from()) || !std::isfinite(s.blend_to()) ||
      !std::isfinite(s.prev_blend_from()) || !std::isfinite(s.prev_blend_to()) || !std::isfinite(s.weight()))
    return Reject::kNonFinite;
  if (!knownMode(s.mode()) || !knownMode(s.previous_mode())) return Reject::kOutOfRange;
  // Weights lie in [0, 1]; the earlier ramp comes first.
  if (!unit(s.blend_from()) || !unit(s.blend_to()) || !unit(s.prev_blend_from()) || !unit(s.prev_blend_to()) ||
      !unit(s.weight()) || s.prev_switch_step() > s.switch_step())
    return Reject::kOutOfRange;
  return std::nullopt;
}

}  // namespace uvms::conversions
