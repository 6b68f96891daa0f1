#include "mpc_step.hpp"

#include <stdexcept>

#include <uvms/conversions/conversions.hpp>

namespace uvms::mpc_service {

ControlStep::ControlStep(const sim::Scenario& scenario) {
  try {
    law_ = std::make_unique<mpc::MpcLaw>(scenario.controller.nominal, scenario.controller.prediction_time);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("--scenario: controller: ") + e.what());
  }
}

void ControlStep::step(const ::uvms::PlantState& state, const ::uvms::Reference& reference,
                       const ::uvms::Compensation* compensation, double weight, ::uvms::Mode mode,
                       std::uint64_t hold_start, ::uvms::ActuatorCommand& out) {
  conversions::fromIdl(state, x_);
  conversions::fromIdl(reference, r_);
  const control::Reference& used = hold_.apply(mode, hold_start, r_);
  law_->compute(x_, used, out_.tau_mpc, ws_);
  out_.compensation = rmpf::Compensation{};
  if (compensation != nullptr) conversions::fromIdl(*compensation, out_.compensation);
  // w == 0: the compensation is zero, so combine gives tau_mpc exactly (as in process).
  out_.tau = rmpf::combine(out_.tau_mpc, out_.compensation, weight);
  out_.weight = weight;
  conversions::toIdl(out_, mode, "mpc", conversions::Stamp{state.vehicle_id(), state.step(), state.t()}, out);
}

}  // namespace uvms::mpc_service
