#include "safety.hpp"

namespace uvms::plant_service {

InputVerdict guardInput(const plant::Vec4& in, const plant::Vec4& limit, plant::Vec4& out) {
  if (!in.allFinite()) return InputVerdict::kRejected;
  const plant::Vec4 clamped = in.cwiseMax(-limit).cwiseMin(limit);
  const bool saturated = (clamped.array() != in.array()).any();
  out = clamped;
  return saturated ? InputVerdict::kSaturated : InputVerdict::kAccepted;
}

HoldLaw::HoldLaw(const control::NominalModel& nominal, const sim::SafetyConfig& safety)
    : model_(nominal.params),
      gravity_(nominal.gravity),
      link_mass_(nominal.params.link_mass),
      safety_(safety) {}

plant::Vec4 HoldLaw::command(const plant::State& x) const {
  plant::Vec4 tau = safety_.hold_kp.cwiseProduct(q_hold_ - x.q) - safety_.hold_kd.cwiseProduct(x.qd);
  if (gravity_) tau += model_.gravityVector(x.q, link_mass_);
  plant::Vec4 out = plant::Vec4::Zero();
  (void)guardInput(tau, safety_.actuator_limit, out);  // non-finite state: zero thrust
  return out;
}

}  // namespace uvms::plant_service
