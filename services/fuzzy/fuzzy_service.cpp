#include "fuzzy_service.hpp"

#include <uvms/conversions/control_vehicle.hpp>
#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/scenario.hpp>

#include "fuzzy_step.hpp"

namespace uvms::fuzzy {

namespace {

class FuzzyVehicle final : public conversions::ControlVehicle {
 public:
  FuzzyVehicle(runtime::Process& p, std::size_t index, const sim::Scenario& scenario)
      : ControlVehicle(p, index, conversions::limitsOf(scenario)), out_(*this, p.writer<::uvms::Compensation>(runtime::kCompensationTopic), conversions::rules<::uvms::Compensation>()), step_(scenario) {}

  void stats(nlohmann::json& j) const override {
    ControlVehicle::stats(j);
    j["write_failures"] = out_.dropped();
    j["deferred_writes"] = out_.deferred();
  }

 protected:
  void runStep(std::uint64_t k) override {
    step_.step(*state_.used(), *reference_.used(), status().weight(k), status().mode(k), status().modeStart(k), sample_);
    out_.write(sample_);
    stepped(k);
  }

 private:
  runtime::Output<::uvms::Compensation> out_;
  CompensatorStep step_;
  ::uvms::Compensation sample_;
};

}  // namespace

runtime::ServiceInfo FuzzyService::info() const {
  return {"fuzzy", "uvms-fuzzy: the compensator (perturbation estimator + fuzzy) -> Compensation",
          runtime::Path::kCritical};
}

void FuzzyService::configure(runtime::Process& process) {
  scenario_ = conversions::loadScenario(process.options().scenario);
  (void)CompensatorStep(scenario_);  // a controller configuration it cannot run: exit 2 now
  process.setRun(static_cast<std::uint64_t>(scenario_.steps()), scenario_.dt);
}

void FuzzyService::open(runtime::Process& process) {
  process.writer<::uvms::Compensation>(runtime::kCompensationTopic);
  conversions::ControlVehicle::openPorts(process);
}

std::unique_ptr<runtime::Vehicle> FuzzyService::makeVehicle(runtime::Process& process, std::size_t index) {
  return std::make_unique<FuzzyVehicle>(process, index, scenario_);
}

}  // namespace uvms::fuzzy
