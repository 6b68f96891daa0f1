#pragma once
/// @file The true plant's step (no DDS, no clock): integrates state k to k + 1 with the
/// command (saturated to the actuator limit) or the fail-safe hold law, and the disturbance
/// (saturated to its limit), and says what acted (PlantState's tau_applied, tau_withheld,
/// held).
#include <cstdint>

#include <uvms/control/types.hpp>
#include <uvms/plant/model.hpp>
#include <uvms/sim/scenario.hpp>

#include "safety.hpp"
#include "uvms.h"

namespace uvms::plant_service {

class PlantStep {
 public:
  explicit PlantStep(const sim::Scenario& scenario);
  /// Step k -> k + 1. command, force: finite (the inputs refuse anything else). held: the
  /// hold law drives instead of the command.
  void step(std::uint64_t k, const plant::Vec4& command, const plant::Vec4& force, bool held);
  /// Starts holding at the current position (the hold law's target).
  void engageHold() { hold_.engage(x_.q); }
  /// The sample of state k (the actuation of the step that ended in it).
  void sample(std::uint32_t vehicle_id, std::uint64_t k, ::uvms::PlantState& out) const;
  const plant::State& state() const { return x_; }

 private:
  double dt_;
  sim::SafetyConfig safety_;
  plant::Plant plant_;
  plant::State x_;
  HoldLaw hold_;
  control::Actuation actuation_;
};

}  // namespace uvms::plant_service
