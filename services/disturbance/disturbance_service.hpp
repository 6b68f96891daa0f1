#pragma once
/// @file uvms-disturbance: DisturbanceApplied(k) from the scenario's disturbances and
/// runtime DisturbanceRequests, published ahead of the plant (runtime/ahead_vehicle.hpp).
/// Every request gets a RequestAck; the schedule and the limits are republished
/// (DisturbanceList, transient-local) after every change, including the removal of a
/// disturbance whose window has closed.
#include <memory>
#include <string>

#include <uvms/runtime/process.hpp>
#include <uvms/runtime/progress.hpp>
#include <uvms/sim/scenario.hpp>

namespace uvms::disturbance {

class DisturbanceService final : public runtime::Service {
 public:
  runtime::ServiceInfo info() const override;
  void addOptions(runtime::CommandLine& command_line) override;
  void configure(runtime::Process& process) override;
  void open(runtime::Process& process) override;
  std::unique_ptr<runtime::Vehicle> makeVehicle(runtime::Process& process, std::size_t index) override;
  std::vector<std::pair<std::string, std::function<bool()>>> readiness(runtime::Process& process) override;
  bool startup(runtime::Process& process) override;

 private:
  sim::Scenario scenario_;
  std::string lookahead_text_ = std::to_string(runtime::kDefaultLookahead);
  std::string settle_text_ = "250";
  std::string max_amplitude_text_ = "10000";
  std::uint64_t lookahead_ = runtime::kDefaultLookahead;
  std::int64_t settle_ms_ = 250;
  double max_amplitude_ = 1e4;
};

}  // namespace uvms::disturbance
