#pragma once
/// @file uvms-plant: the true plant. Lockstep: step k needs ActuatorCommand(k) and
/// DisturbanceApplied(k), and publishes PlantState(k + 1) (PlantState(0) starts the loop).
/// Real time: a tick at --rate-hz integrates with the newest command and the disturbance
/// of the step, and hands the actuators to the fail-safe hold law when no fresh command
/// came within the scenario's command timeout (docs/reliability.md).
#include <memory>
#include <string>

#include <uvms/runtime/process.hpp>
#include <uvms/sim/scenario.hpp>

namespace uvms::plant_service {

struct PlantOptions {
  std::string min_state_readers_text = "1";
  std::string settle_text = "250";
  std::string ack_timeout_text = "2000";
  std::string pace_text = "0";
  /// PlantState readers that must be matched before PlantState(0) goes out.
  int min_state_readers = 1;
  /// Extra wait after everything matched, so the peers' other endpoints match too [ms].
  std::int64_t settle_ms = 250;
  /// Bounded wait for the last state to be acknowledged before exiting [ms].
  std::int64_t ack_timeout_ms = 2000;
  /// Lockstep only: at most this many simulated seconds per wall second (0: unpaced).
  double pace = 0.0;
};

class PlantService final : public runtime::Service {
 public:
  runtime::ServiceInfo info() const override;
  void addOptions(runtime::CommandLine& command_line) override;
  void configure(runtime::Process& process) override;
  void open(runtime::Process& process) override;
  std::unique_ptr<runtime::Vehicle> makeVehicle(runtime::Process& process, std::size_t index) override;
  std::vector<std::pair<std::string, std::function<bool()>>> readiness(runtime::Process& process) override;
  bool startup(runtime::Process& process) override;
  void shutdown(runtime::Process& process) override;

 private:
  bool closeTheLoop(runtime::Process& process);
  PlantOptions options_;
  sim::Scenario scenario_;
};

}  // namespace uvms::plant_service
