#include "disturbance_service.hpp"

#include <spdlog/spdlog.h>

#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/scenario.hpp>
#include <uvms/runtime/ahead_vehicle.hpp>
#include <uvms/runtime/answered_requests.hpp>

#include "disturbance_step.hpp"

namespace uvms::disturbance {

namespace {

class DisturbanceVehicle final : public runtime::AheadVehicle {
 public:
  DisturbanceVehicle(runtime::Process& p, std::size_t index, const sim::Scenario& scenario, std::uint64_t lookahead,
                     double max_amplitude)
      : AheadVehicle(p, index, lookahead, p.writer<::uvms::DisturbanceApplied>(runtime::kDisturbanceAppliedTopic),
                      conversions::rules<::uvms::PlantState>(conversions::limitsOf(scenario))),
        requests_("DisturbanceRequest"),
        out_(*this, p.writer<::uvms::DisturbanceApplied>(runtime::kDisturbanceAppliedTopic), conversions::rules<::uvms::DisturbanceApplied>()),
        acks_(p.writer<::uvms::RequestAck>(runtime::kRequestAckTopic)),
        lists_(p.writer<::uvms::DisturbanceList>(runtime::kDisturbanceListTopic)),
        step_(scenario, max_amplitude),
        max_amplitude_(max_amplitude) {
    p.port<::uvms::DisturbanceRequest>(runtime::kDisturbanceRequestTopic).attach(*this, requests_);
    publishList();  // transient-local: `uvmsctl list` works before the loop starts
  }

  void onSample(runtime::InputBase& input, std::int64_t now) override {
    if (&input != &requests_) {
      AheadVehicle::onSample(input, now);
      removeEnded();
      return;
    }
    removeEnded();  // before the requests: an ended entry never makes an ADD find the list full
    ::uvms::DisturbanceRequest req;
    while (requests_.pop(req)) handle(req);
  }

  void stats(nlohmann::json& j) const override {
    AheadVehicle::stats(j);
    j["requests_accepted"] = accepted_;
    j["requests_rejected"] = rejected_;
    j["active_disturbances"] = step_.active();
    j["ended_removed"] = ended_;
    j["max_amplitude"] = max_amplitude_;
    j["write_failures"] = out_.dropped();
    j["deferred_writes"] = out_.deferred();
    j["inputs"]["DisturbanceRequest"] = requests_.json();
  }

 protected:
  void publish(std::uint64_t k) override {
    step_.step(id(), k, sample_);
    out_.write(sample_);
  }

 private:
  void publishList() {
    step_.list(id(), nextStep(), ++revision_, list_);
    if (!lists_.tryWrite(list_)) spdlog::warn("disturbance list revision {} refused by DDS", revision_);
  }

  // Only once the loop is past step 0: before, a late reader gets steps 0.. republished.
  void removeEnded() {
    if (stateStep() == 0) return;
    const auto removed = step_.removeEnded(nextStep());
    if (removed.empty()) return;
    for (const auto& r : removed) spdlog::info("disturbance {}: removed from the list", r);
    ended_ += removed.size();
    publishList();
  }

  void handle(const ::uvms::DisturbanceRequest& req) {
    const std::string requester = req.requester().c_str();
    if (const auto* seen = answered_.find(requester, req.request_id())) {
      acks_.tryWrite(*seen);  // a retry: same answer, nothing applied again
      return;
    }
    std::string reason;
    std::uint32_t id = 0;
    const bool ok = step_.apply(req, nextStep(), reason, id);  // changes take effect from here on
    (ok ? accepted_ : rejected_) += 1;
    if (ok) {
      publishList();
      spdlog::info("request {} from '{}' accepted at state step {}: {}", req.request_id(), requester, stateStep(), reason);
    } else {
      spdlog::warn("request {} from '{}' rejected: {}", req.request_id(), requester, reason);
    }
    ack_.vehicle_id(req.vehicle_id());
    ack_.request_id(req.request_id());
    ack_.service("disturbance");
    ack_.accepted(ok);
    if (reason.size() > 127) reason.resize(127);  // string<128>
    ack_.reason(reason.c_str());
    ack_.assigned_id(ok && req.op() == ::uvms::DISTURBANCE_ADD ? id : 0);
    answered_.remember(requester, req.request_id(), ack_);
    if (!acks_.tryWrite(ack_)) spdlog::warn("ack of request {} refused by DDS", req.request_id());
  }

  runtime::EventInput<::uvms::DisturbanceRequest> requests_;
  runtime::Output<::uvms::DisturbanceApplied> out_;
  runtime::Writer<::uvms::RequestAck>& acks_;
  runtime::Writer<::uvms::DisturbanceList>& lists_;
  DisturbanceStep step_;
  double max_amplitude_;
  runtime::AnsweredRequests answered_;
  ::uvms::DisturbanceApplied sample_;
  ::uvms::DisturbanceList list_;
  ::uvms::RequestAck ack_;
  std::uint64_t revision_ = 0;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t ended_ = 0;
};

}  // namespace

runtime::ServiceInfo DisturbanceService::info() const {
  return {"disturbance", "uvms-disturbance: the disturbance injector (scenario schedule + runtime requests)",
          runtime::Path::kOffPath};
}

void DisturbanceService::addOptions(runtime::CommandLine& cl) {
  cl.app().add_option("--lookahead", lookahead_text_, "Steps published ahead of the plant's progress, 1..48 (default 8; at least one progress period)");
  cl.app().add_option("--settle-ms", settle_text_, "Extra wait after the first reader matched [ms] (default 250)");
  cl.app().add_option("--max-amplitude", max_amplitude_text_,
                      "Largest |amplitude| and |offset| a request may set [N or N m] (default 10000)");
  cl.check([this] {
    lookahead_ = runtime::parseUnsigned("--lookahead", lookahead_text_, 1, 48);
    settle_ms_ = static_cast<std::int64_t>(runtime::parseUnsigned("--settle-ms", settle_text_, 0, 10000));
    max_amplitude_ = runtime::parseNumber("--max-amplitude", max_amplitude_text_, 0.0, 1e12, true);
  });
}

void DisturbanceService::configure(runtime::Process& process) {
  scenario_ = conversions::loadScenario(process.options().scenario);
  (void)DisturbanceStep(scenario_, max_amplitude_);  // disturbances that do not build: exit 2 now
  process.setRun(static_cast<std::uint64_t>(scenario_.steps()), scenario_.dt);
}

void DisturbanceService::open(runtime::Process& process) {
  process.writer<::uvms::DisturbanceApplied>(runtime::kDisturbanceAppliedTopic);
  process.writer<::uvms::RequestAck>(runtime::kRequestAckTopic);
  process.writer<::uvms::DisturbanceList>(runtime::kDisturbanceListTopic);
  process.port<::uvms::PlantState>(runtime::kPlantProgressTopic);
  process.port<::uvms::DisturbanceRequest>(runtime::kDisturbanceRequestTopic);
}

std::unique_ptr<runtime::Vehicle> DisturbanceService::makeVehicle(runtime::Process& process, std::size_t index) {
  return std::make_unique<DisturbanceVehicle>(process, index, scenario_, lookahead_, max_amplitude_);
}

std::vector<std::pair<std::string, std::function<bool()>>> DisturbanceService::readiness(runtime::Process& process) {
  auto& w = process.writer<::uvms::DisturbanceApplied>(runtime::kDisturbanceAppliedTopic);
  return {{"a reader on uvms/disturbance/applied", [&w] { return w.matched() >= 1; }}};
}

bool DisturbanceService::startup(runtime::Process& process) {
  return process.sleepUntil(runtime::monoNs() + settle_ms_ * 1000000);
}

}  // namespace uvms::disturbance
