#include "reference_service.hpp"

#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/scenario.hpp>
#include <uvms/runtime/ahead_vehicle.hpp>

#include "reference_step.hpp"

namespace uvms::reference {

namespace {

class ReferenceVehicle final : public runtime::AheadVehicle {
 public:
  ReferenceVehicle(runtime::Process& p, std::size_t index, const sim::Scenario& scenario, std::uint64_t lookahead)
      : AheadVehicle(p, index, lookahead, p.writer<::uvms::Reference>(runtime::kReferenceTopic),
                      conversions::rules<::uvms::PlantState>(conversions::limitsOf(scenario))),
        out_(*this, p.writer<::uvms::Reference>(runtime::kReferenceTopic), conversions::rules<::uvms::Reference>()),
        step_(scenario) {}

  void stats(nlohmann::json& j) const override {
    AheadVehicle::stats(j);
    j["write_failures"] = out_.dropped();
    j["deferred_writes"] = out_.deferred();
  }

 protected:
  void publish(std::uint64_t k) override {
    step_.step(id(), k, sample_);
    out_.write(sample_);
  }

 private:
  runtime::Output<::uvms::Reference> out_;
  ReferenceStep step_;
  ::uvms::Reference sample_;
};

}  // namespace

runtime::ServiceInfo ReferenceService::info() const {
  return {"reference", "uvms-reference: the scenario's desired trajectory, published ahead of the plant",
          runtime::Path::kOffPath};
}

void ReferenceService::addOptions(runtime::CommandLine& cl) {
  cl.app().add_option("--lookahead", lookahead_text_, "Steps published ahead of the plant's progress, 1..48 (default 8; at least one progress period)");
  cl.app().add_option("--settle-ms", settle_text_, "Extra wait after the first reader matched [ms] (default 250)");
  cl.check([this] {
    lookahead_ = runtime::parseUnsigned("--lookahead", lookahead_text_, 1, 48);
    settle_ms_ = static_cast<std::int64_t>(runtime::parseUnsigned("--settle-ms", settle_text_, 0, 10000));
  });
}

void ReferenceService::configure(runtime::Process& process) {
  scenario_ = conversions::loadScenario(process.options().scenario);
  process.setRun(static_cast<std::uint64_t>(scenario_.steps()), scenario_.dt);
}

void ReferenceService::open(runtime::Process& process) {
  process.writer<::uvms::Reference>(runtime::kReferenceTopic);
  process.port<::uvms::PlantState>(runtime::kPlantProgressTopic);
}

std::unique_ptr<runtime::Vehicle> ReferenceService::makeVehicle(runtime::Process& process, std::size_t index) {
  return std::make_unique<ReferenceVehicle>(process, index, scenario_, lookahead_);
}

std::vector<std::pair<std::string, std::function<bool()>>> ReferenceService::readiness(runtime::Process& process) {
  auto& w = process.writer<::uvms::Reference>(runtime::kReferenceTopic);
  return {{"a reader on uvms/reference/trajectory", [&w] { return w.matched() >= 1; }}};
}

bool ReferenceService::startup(runtime::Process& process) {
  // Matching is per endpoint pair: give each peer's other endpoints a moment to match too.
  return process.sleepUntil(runtime::monoNs() + settle_ms_ * 1000000);
}

}  // namespace uvms::reference
