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
    : dt_(scenario.dt), actuator_limit_(scenario.safety.actuator_limit), compensator_(makeCompensator(scenario)) {}

void CompensatorStep::step(const ::uvms::PlantState& state, const ::uvms::Reference& reference, double weight,
                           ::uvms::Mode mode, std::uint64_t hold_start, const ::uvms::ActuatorCommand* command,
                           ::uvms::Compensation& out) {
  conversions::fromIdl(state, x_);
  conversions::fromIdl(reference, r_);
  conversions::fromIdl(state, previous_);  // what the plant did with the last command
  // The estimator's loop assumes the last compensation went out with the ramp's weight. When
  // mpc applied another (plain MPC: the compensation late, expired or refused), the
  // difference was withheld from the command like saturation; untold, the estimator
  // integrates a loop it is not in and winds up past what mpc accepts (docs/reliability.md).
  // Only when the plant applied that very command (its saturated torque, bitwise): a late
  // one leaves an older command in force, whose weight is not known here.
  if (command != nullptr && stepped_ && command->step() == last_step_ && command->step() + 1 == state.step() &&
      command->weight() != last_weight_ && !previous_.held &&
      conversions::commandTau(*command).cwiseMax(-actuator_limit_).cwiseMin(actuator_limit_) == previous_.applied) {
    previous_.withheld += (command->weight() - last_weight_) * last_total_;
    ++reweighted_;
  }
  const control::Reference& used = hold_.apply(mode, hold_start, r_);
  compensator_.step(x_, used, previous_, weight, dt_, c_);
  conversions::toIdl(c_, weight, conversions::Stamp{state.vehicle_id(), state.step(), state.t()}, out);
  stepped_ = true;
  last_step_ = state.step();
  last_weight_ = weight;
  last_total_ = c_.total;
}

}  // namespace uvms::fuzzy
