#include <uvms/conversions/rules.hpp>

#include <cmath>

#include <uvms/conversions/conversions.hpp>

namespace uvms::conversions {

namespace {
bool finite(const std::array<double, 4>& a) { return toVec4(a).allFinite(); }
bool knownMode(::uvms::Mode m) {
  const auto v = static_cast<int>(m);
  return v >= static_cast<int>(::uvms::MODE_MPC) && v <= static_cast<int>(::uvms::MODE_HOLD);
}
}  // namespace

std::optional<Reject> check(const ::uvms::PlantState& s) {
  if (!std::isfinite(s.t()) || !finite(s.q()) || !finite(s.qd()) || !finite(s.tau_applied()) ||
      !finite(s.tau_withheld()))
    return Reject::kNonFinite;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::Reference& s) {
  if (!std::isfinite(s.t()) || !finite(s.q()) || !finite(s.qd()) || !finite(s.qdd())) return Reject::kNonFinite;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::Compensation& s) {
  if (!finite(s.delta_est()) || !finite(s.rho()) || !finite(s.u_fuzzy()) || !finite(s.total()) ||
      !std::isfinite(s.weight()))
    return Reject::kNonFinite;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::ActuatorCommand& s) {
  if (!finite(s.tau()) || !finite(s.tau_mpc()) || !std::isfinite(s.weight())) return Reject::kNonFinite;
  if (!knownMode(s.mode())) return Reject::kOutOfRange;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::DisturbanceApplied& s) {
  if (!std::isfinite(s.t()) || !finite(s.force())) return Reject::kNonFinite;
  return std::nullopt;
}

std::optional<Reject> check(const ::uvms::SupervisorStatus& s) {
  if (!knownMode(s.mode()) || !knownMode(s.previous_mode())) return Reject::kOutOfRange;
  if (!std::isfinite(s.blend_from()) || !std::isfinite(s.blend_to()) || !std::isfinite(s.prev_blend_from()) ||
      !std::isfinite(s.prev_blend_to()))
    return Reject::kNonFinite;
  return std::nullopt;
}

}  // namespace uvms::conversions
