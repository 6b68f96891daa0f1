#pragma once
/// @file uvms-mpc: the MPC core service. Step k needs PlantState(k), Reference(k), a
/// SupervisorStatus promising k and, when the weight w(k) is not zero, Compensation(k); it
/// publishes ActuatorCommand(k). In real time the state starts the step, the compensation
/// is waited for at most --comp-wait-us, an older one is used while at most
/// --comp-max-age-ms old, and without one the command is plain MPC (w = 0).
#include <memory>
#include <string>

#include <uvms/runtime/process.hpp>
#include <uvms/sim/scenario.hpp>

namespace uvms::mpc_service {

/// The default compensation wait, as a fraction of the real-time tick period (1 / --rate-hz):
/// the compensator serves its vehicles in turn, so its answer for the last of N comes
/// about N steps' work after the state, and that scales with the period the fleet is sized
/// for, not with a fixed time. A fifth leaves four fifths for the MPC step, its write and the
/// hop to the plant; at 1 kHz it is 200 us.
inline constexpr double kCompWaitFraction = 0.2;

struct MpcOptions {
  std::string comp_wait_us = "auto";    ///< --comp-wait-us (converted strictly)
  std::string comp_max_age_ms = "20";   ///< --comp-max-age-ms
  double wait_us = -1.0;                ///< < 0: kCompWaitFraction of the tick period
  double max_age_ms = 20.0;
};

class MpcService final : public runtime::Service {
 public:
  runtime::ServiceInfo info() const override;
  void addOptions(runtime::CommandLine& command_line) override;
  void configure(runtime::Process& process) override;
  void open(runtime::Process& process) override;
  std::unique_ptr<runtime::Vehicle> makeVehicle(runtime::Process& process, std::size_t index) override;

 private:
  MpcOptions options_;
  sim::Scenario scenario_;
};

}  // namespace uvms::mpc_service
