#pragma once
/// @file uvms-fuzzy: the compensator service. Step k needs PlantState(k), Reference(k) and
/// a SupervisorStatus promising k; it publishes Compensation(k). In real time the state
/// starts the step and the newest reference stands in for a missing one.
#include <memory>

#include <uvms/conversions/status.hpp>
#include <uvms/runtime/process.hpp>
#include <uvms/sim/scenario.hpp>

namespace uvms::fuzzy {

class FuzzyService final : public runtime::Service {
 public:
  runtime::ServiceInfo info() const override;
  void configure(runtime::Process& process) override;
  void open(runtime::Process& process) override;
  std::unique_ptr<runtime::Vehicle> makeVehicle(runtime::Process& process, std::size_t index) override;

 private:
  sim::Scenario scenario_;
};

}  // namespace uvms::fuzzy
