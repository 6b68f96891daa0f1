#include "fuzzy_step.hpp"

#include <stdexcept>

#include <uvms/conversions/conversions.hpp>

namespace uvms::fuzzy {

namespace {
rmpf::Compensator makeCompensator(const sim::Scenario& scenario) {
  try {
    return rmpf::Compensator(scenario.controller);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("--scenario: controller: ") + e.what());
  }
}
}  // namespace

CompensatorStep::CompensatorStep(const sim::Scenario& scenario)
    : dt_(scenario.dt), compensator_(makeCompensator(scenario)) {}

void CompensatorStep::step(const ::uvms::PlantState& state, const ::uvms::Reference& reference, double weight,
                           ::uvms::Mode mode, std::uint64_t hold_start, ::uvms::Compensation& out) {
  conversions::fromIdl(state, x_);
  conversions::fromIdl(reference, r_);
  conversions::fromIdl(state, previous_);  // what the plant did with the last command
  const control::Reference& used = hold_.apply(mode, hold_start, r_);
  compensator_.step(x_, used, previous_, weight, dt_, c_);
  conversions::toIdl(c_, weight, conversions::Stamp{state.vehicle_id(), state.step(), state.t()}, out);
}

}  // namespace uvms::fuzzy
