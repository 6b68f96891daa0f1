#pragma once
/// @file The compensator's step (paper: Lyapunov perturbation estimator + 49-rule fuzzy
/// compensator): state k, reference k and the mode in force at k -> Compensation(k). No DDS,
/// no clock, no logging: the same arithmetic as the in-process runner.
#include <cstdint>

#include <uvms/control/rmpf.hpp>
#include <uvms/conversions/status.hpp>
#include <uvms/sim/scenario.hpp>

#include "uvms.h"

namespace uvms::fuzzy {

class CompensatorStep {
 public:
  /// Throws std::invalid_argument (one line) for a controller configuration it cannot run.
  explicit CompensatorStep(const sim::Scenario& scenario);
  /// weight, mode and hold_start: the supervisor's ramp in force at the state's step.
  /// command: mpc's command for the step before (null when none arrived): the blend weight it
  /// applied, which departs from the ramp's when mpc ran without this compensation.
  void step(const ::uvms::PlantState& state, const ::uvms::Reference& reference, double weight,
            ::uvms::Mode mode, std::uint64_t hold_start, const ::uvms::ActuatorCommand* command,
            ::uvms::Compensation& out);
  /// Steps whose compensation mpc applied with another weight than the ramp's.
  std::uint64_t reweighted() const { return reweighted_; }

 private:
  double dt_;
  plant::Vec4 actuator_limit_;  // the plant's saturation, to tell which command it applied
  rmpf::Compensator compensator_;
  conversions::HoldReference hold_;
  plant::State x_;
  control::Reference r_;
  control::Actuation previous_;
  rmpf::Compensation c_;
  std::uint64_t reweighted_ = 0;
  bool stepped_ = false;       // the last step's output, for the weight mpc applied to it
  std::uint64_t last_step_ = 0;
  double last_weight_ = 0.0;
  plant::Vec4 last_total_ = plant::Vec4::Zero();
};

}  // namespace uvms::fuzzy
