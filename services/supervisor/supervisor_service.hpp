#pragma once
/// @file uvms-supervisor: the mode plan and runtime ModeRequests -> SupervisorStatus (the
/// ramps in force and how far ahead they are promised), RequestAck, and the health of its
/// vehicle's services from their heartbeats and loop statistics -> HealthStatus.
#include <memory>
#include <string>
#include <vector>

#include <uvms/runtime/process.hpp>
#include <uvms/runtime/progress.hpp>
#include <uvms/sim/scenario.hpp>

#include "planner.hpp"

namespace uvms::supervisor {

struct SupervisorOptions {
  std::string mode_plan;              ///< --mode-plan "0:mpc,10:rmpf" (else the scenario's)
  std::string lookahead_text = std::to_string(runtime::kDefaultLookahead);   ///< --lookahead W [steps] (lockstep horizon)
  std::string status_hz_text = "10";  ///< --status-hz: real-time status rate [Hz]
  std::uint64_t lookahead = runtime::kDefaultLookahead;
  double status_hz = 10.0;
};

class SupervisorService final : public runtime::Service {
 public:
  runtime::ServiceInfo info() const override;
  void addOptions(runtime::CommandLine& command_line) override;
  void configure(runtime::Process& process) override;
  void open(runtime::Process& process) override;
  std::unique_ptr<runtime::Vehicle> makeVehicle(runtime::Process& process, std::size_t index) override;

 private:
  SupervisorOptions options_;
  sim::Scenario scenario_;
  /// Per vehicle: the plan, with the requests a restarted instance replays from its journal.
  std::vector<std::vector<PlannedSwitch>> plans_;
  std::vector<nlohmann::json> journals_;
};

}  // namespace uvms::supervisor
