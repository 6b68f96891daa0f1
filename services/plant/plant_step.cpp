#include "plant_step.hpp"

#include <uvms/conversions/conversions.hpp>

namespace uvms::plant_service {

PlantStep::PlantStep(const sim::Scenario& scenario)
    : dt_(scenario.dt),
      safety_(scenario.safety),
      plant_(scenario.plant, scenario.plant_options),
      x_(scenario.initial),
      hold_(scenario.controller.nominal, scenario.safety) {}

void PlantStep::step(std::uint64_t k, const plant::Vec4& command, const plant::Vec4& force, bool held) {
  plant::Vec4 applied = plant::Vec4::Zero();
  plant::Vec4 withheld = plant::Vec4::Zero();
  if (held) {
    applied = hold_.command(x_);
  } else {
    (void)guardInput(command, safety_.actuator_limit, applied);
    withheld = command - applied;
  }
  plant::Vec4 dist = plant::Vec4::Zero();
  (void)guardInput(force, safety_.disturbance_limit, dist);
  plant_.step(x_, static_cast<double>(k) * dt_, dt_, applied, dist);
  actuation_ = control::Actuation{applied, withheld, held};
}

void PlantStep::sample(std::uint32_t vehicle_id, std::uint64_t k, ::uvms::PlantState& out) const {
  conversions::toIdl(x_, conversions::Stamp{vehicle_id, k, static_cast<double>(k) * dt_}, out);
  conversions::toIdl(actuation_, out);
}

}  // namespace uvms::plant_service
