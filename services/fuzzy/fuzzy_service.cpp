#include "fuzzy_service.hpp"

#include <uvms/conversions/control_vehicle.hpp>
#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/scenario.hpp>
#include <uvms/runtime/time.hpp>

#include "fuzzy_step.hpp"

namespace uvms::fuzzy {

namespace {

class FuzzyVehicle final : public conversions::ControlVehicle {
 public:
  FuzzyVehicle(runtime::Process& p, std::size_t index, const sim::Scenario& scenario)
      : ControlVehicle(p, index, conversions::limitsOf(scenario)),
        command_("ActuatorCommand"),
        out_(*this, p.writer<::uvms::Compensation>(runtime::kCompensationTopic), conversions::rules<::uvms::Compensation>()),
        step_(scenario) {
    // Real time: mpc's commands tell the weight it applied to the last compensation (not an
    // input the step waits for; its window is the fuzzy's own progress, set in runStep).
    // Lockstep needs none: mpc waits for compensation(k), so it always applies the ramp's
    // weight, and the run stays independent of when a command arrives.
    if (p.lockstep()) return;
    command_.rules = conversions::rules<::uvms::ActuatorCommand>(conversions::limitsOf(scenario));
    command_.setLastStep(p.steps());
    command_.followNewest(p.stepPeriodNs());
    p.port<::uvms::ActuatorCommand>(runtime::kActuatorCommandTopic).attach(*this, command_);
    reads_commands_ = true;
  }

  void stats(nlohmann::json& j) const override {
    ControlVehicle::stats(j);
    j["write_failures"] = out_.dropped();
    j["reweighted_compensations"] = step_.reweighted();
    j["deferred_writes"] = out_.deferred();
  }

 protected:
  void runStep(std::uint64_t k) override {
    const ::uvms::ActuatorCommand* previous = reads_commands_ && k > 0 ? command_.get(k - 1) : nullptr;
    step_.step(*state_.used(), *reference_.used(), status().weight(k), status().mode(k), status().modeStart(k),
               previous, sample_);
    out_.write(sample_);
    if (reads_commands_) command_.setFloor(k, runtime::monoNs());  // command k is the next one needed
    stepped(k);
  }

 private:
  runtime::StepInput<::uvms::ActuatorCommand> command_;
  bool reads_commands_ = false;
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
  if (!process.lockstep()) process.port<::uvms::ActuatorCommand>(runtime::kActuatorCommandTopic);
}

std::unique_ptr<runtime::Vehicle> FuzzyService::makeVehicle(runtime::Process& process, std::size_t index) {
  return std::make_unique<FuzzyVehicle>(process, index, scenario_);
}

}  // namespace uvms::fuzzy
