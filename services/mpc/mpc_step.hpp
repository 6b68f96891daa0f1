#pragma once
/// @file The MPC core's step (paper: closed-form MPC law, eq. 46's blend): state k,
/// reference k, the compensation and weight of k -> ActuatorCommand(k). No DDS, no clock.
#include <cstdint>
#include <memory>

#include <uvms/control/mpc.hpp>
#include <uvms/control/rmpf.hpp>
#include <uvms/conversions/status.hpp>
#include <uvms/sim/scenario.hpp>

#include "uvms.h"

namespace uvms::mpc_service {

class ControlStep {
 public:
  /// Throws std::invalid_argument (one line) for a controller configuration it cannot run.
  explicit ControlStep(const sim::Scenario& scenario);
  /// compensation: null when w is 0 (then tau = tau_MPC exactly, as in process).
  void step(const ::uvms::PlantState& state, const ::uvms::Reference& reference,
            const ::uvms::Compensation* compensation, double weight, ::uvms::Mode mode,
            std::uint64_t hold_start, ::uvms::ActuatorCommand& out);

 private:
  std::unique_ptr<mpc::MpcLaw> law_;
  mpc::Workspace ws_;
  conversions::HoldReference hold_;
  plant::State x_;
  control::Reference r_;
  rmpf::ControlOutput out_;
};

}  // namespace uvms::mpc_service
