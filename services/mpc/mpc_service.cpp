#include "mpc_service.hpp"

#include <cmath>

#include <spdlog/spdlog.h>

#include <uvms/conversions/control_vehicle.hpp>
#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/scenario.hpp>

#include "mpc_step.hpp"

namespace uvms::mpc_service {

namespace {

class MpcVehicle final : public conversions::ControlVehicle {
 public:
  MpcVehicle(runtime::Process& p, std::size_t index, const sim::Scenario& scenario, const MpcOptions& o)
      : ControlVehicle(p, index, conversions::limitsOf(scenario)),
        compensation_("Compensation"),
        out_(*this, p.writer<::uvms::ActuatorCommand>(runtime::kActuatorCommandTopic), conversions::rules<::uvms::ActuatorCommand>()),
        step_(scenario),
        max_age_ms_(o.max_age_ms),
        wait_us_(o.wait_us >= 0.0 ? o.wait_us : kCompWaitFraction * 1e6 / p.options().rate_hz) {
    compensation_.rules = conversions::rules<::uvms::Compensation>(conversions::limitsOf(scenario));
    p.port<::uvms::Compensation>(runtime::kCompensationTopic).attach(*this, compensation_);
    // "At most this old" in whole steps, rounded down: never lets an older one through.
    runtime::Staleness comp;
    comp.wait_ns = static_cast<std::int64_t>(wait_us_ * 1e3);
    comp.max_age = static_cast<std::uint64_t>(std::floor(o.max_age_ms * 1e-3 / scenario.dt + 1e-9));
    comp.optional = true;
    // Needed while the weight is not zero (the status is declared before it).
    join().need(
        compensation_, [this](std::uint64_t k) { return status().weight(k) != 0.0; }, comp);
    // Lockstep at weight zero: the compensator stays within half its state window of this
    // step (the plant is one step ahead of it), so a later switch to RMPF finds it current.
    join().bound(compensation_, runtime::kStateAhead / 2);
  }

  void stats(nlohmann::json& j) const override {
    ControlVehicle::stats(j);
    const auto& comp = join().uses(compensation_);
    j["compensation_waits"] = comp.waited;
    j["stale_compensations"] = comp.older;
    j["expired_compensations"] = comp.none;
    j["compensation_expiry_episodes"] = comp.episodes;
    j["compensation_max_age_ms"] = max_age_ms_;
    if (!process().lockstep()) j["compensation_wait_us"] = wait_us_;
    j["rejected_compensations"] = compensation_.rejected().total();
    j["write_failures"] = out_.dropped();
    j["deferred_writes"] = out_.deferred();
  }

 protected:
  void runStep(std::uint64_t k) override {
    const conversions::StatusTracker& st = status();
    const ::uvms::Compensation* c = compensation_.used();
    const double w = st.weight(k);
    // Real time: without a usable compensation the command is plain MPC (w = 0).
    const double applied = c != nullptr ? w : 0.0;
    if (w != 0.0) noteCompensation(k, c != nullptr);
    step_.step(*state_.used(), *reference_.used(), c, applied, st.mode(k), st.modeStart(k), sample_);
    out_.write(sample_);
    stepped(k);
  }

 private:
  // One line when the compensation goes too old for the commands, one when it returns.
  void noteCompensation(std::uint64_t k, bool usable) {
    if (usable == comp_ok_) return;
    comp_ok_ = usable;
    if (usable)
      spdlog::info("step {}: compensation back (step {}): w = {} again", k, compensation_.newest(), status().weight(k));
    else
      spdlog::warn("step {}: newest compensation is for step {} (more than {} ms old): plain MPC (w = 0) "
                   "until the compensator returns",
                   k, compensation_.newest(), max_age_ms_);
  }

  runtime::StepInput<::uvms::Compensation> compensation_;
  runtime::Output<::uvms::ActuatorCommand> out_;
  ControlStep step_;
  double max_age_ms_;
  double wait_us_;
  bool comp_ok_ = true;
  ::uvms::ActuatorCommand sample_;
};

}  // namespace

runtime::ServiceInfo MpcService::info() const {
  return {"mpc", "uvms-mpc: the MPC core (closed-form MPC + the blend of the compensation) -> ActuatorCommand",
          runtime::Path::kCritical};
}

void MpcService::addOptions(runtime::CommandLine& cl) {
  cl.app().add_option("--comp-wait-us", options_.comp_wait_us,
                      "Real time: wait at most this long for the step's compensation [us] (default auto: a "
                      "fifth of the tick period 1 / --rate-hz)");
  cl.app().add_option("--comp-max-age-ms", options_.comp_max_age_ms,
                      "Real time: use an older compensation only while at most this old [ms], then plain "
                      "MPC until it returns (default 20)");
  cl.check([this] {
    if (options_.comp_wait_us == "auto") {
      options_.wait_us = -1.0;
    } else {
      try {
        options_.wait_us = runtime::parseNumber("--comp-wait-us", options_.comp_wait_us, 0.0, 1e6);
      } catch (const runtime::UsageError& e) {
        std::string what = e.what();
        if (const auto at = what.find("must be "); at != std::string::npos) what.insert(at + 8, "auto or ");
        throw runtime::UsageError(what);
      }
    }
    options_.max_age_ms = runtime::parseNumber("--comp-max-age-ms", options_.comp_max_age_ms, 0.0, 1e4);
  });
}

void MpcService::configure(runtime::Process& process) {
  scenario_ = conversions::loadScenario(process.options().scenario);
  (void)ControlStep(scenario_);  // a controller configuration it cannot run: exit 2 now
  process.setRun(static_cast<std::uint64_t>(scenario_.steps()), scenario_.dt);
}

void MpcService::open(runtime::Process& process) {
  process.writer<::uvms::ActuatorCommand>(runtime::kActuatorCommandTopic);
  conversions::ControlVehicle::openPorts(process);
  process.port<::uvms::Compensation>(runtime::kCompensationTopic);
}

std::unique_ptr<runtime::Vehicle> MpcService::makeVehicle(runtime::Process& process, std::size_t index) {
  return std::make_unique<MpcVehicle>(process, index, scenario_, options_);
}

}  // namespace uvms::mpc_service
