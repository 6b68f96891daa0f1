#include "supervisor_service.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <spdlog/spdlog.h>

#include <uvms/app/files.hpp>
#include <uvms/conversions/conversions.hpp>
#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/scenario.hpp>
#include <uvms/runtime/answered_requests.hpp>
#include <uvms/runtime/progress.hpp>
#include <uvms/runtime/time.hpp>
#include <uvms/sim/mode_schedule.hpp>

#include "health.hpp"
#include "reference_step.hpp"

namespace {
/// A time for an ack line: %.6g (68.001, 5).
std::string formatTime(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", t);
  return buf;
}
}  // namespace

namespace uvms::supervisor {

namespace {

using runtime::monoNs;
namespace rt = runtime;

::uvms::Mode toIdl(sim::Mode m) { return m == sim::Mode::kRmpf ? ::uvms::MODE_RMPF : ::uvms::MODE_MPC; }

// Field of a journal object, or "" (no json::value(): GCC warns through it).
std::string textOf(const nlohmann::json& o, const char* key) {
  const auto it = o.find(key);
  return it != o.end() && it->is_string() ? it->get<std::string>() : std::string();
}

class SupervisorVehicle final : public rt::Vehicle {
 public:
  SupervisorVehicle(rt::Process& p, std::size_t index, const sim::Scenario& scenario, const SupervisorOptions& o,
                    std::vector<PlannedSwitch> plan, nlohmann::json journal)
      : Vehicle(p, index),
        states_("PlantState", 4096),
        requests_("ModeRequest"),
        beats_("Heartbeat", 256),
        loop_stats_("LoopStats", 256),
        status_(p.writer<::uvms::SupervisorStatus>(rt::kSupervisorStatusTopic)),
        acks_(p.writer<::uvms::RequestAck>(rt::kRequestAckTopic)),
        health_writer_(p.writer<::uvms::HealthStatus>(rt::kHealthStatusTopic)),
        dt_(scenario.dt),
        lookahead_(horizon(p, o.lookahead)),
        refresh_(std::max<std::uint64_t>(1, lookahead_ / 2)),
        status_period_ns_(static_cast<std::int64_t>(1e9 / o.status_hz)),
        journal_path_(p.outDir(index) + "/supervisor.journal.json"),
        journal_(std::move(journal)),
        health_({{"plant", LivenessSource::kHeartbeat},
                 {"reference", LivenessSource::kHeartbeat},
                 {"disturbance", LivenessSource::kHeartbeat},
                 {"mpc", LivenessSource::kHeartbeat},
                 {"fuzzy", LivenessSource::kHeartbeat},
                 // Its own row: DDS delivers its heartbeat and LoopStats to its own readers,
                 // so its rejections and loop figures are in the table like the others'.
                 {"supervisor", LivenessSource::kHeartbeat},
                 {"recorder", LivenessSource::kHeartbeat, true}},
                HealthWindows{}),
        reference_(scenario) {
    recovered_ = !journal_.empty();
    // A restarted instance's answers to the requests it accepted before (a requester
    // still retrying gets the same ack).
    for (const auto& e : journal_) {
      ::uvms::Mode mode = ::uvms::MODE_MPC;
      if (!e.contains("request_id") || !e.at("request_id").is_number_unsigned() ||
          !conversions::modeFromString(textOf(e, "mode"), mode))
        continue;
      ::uvms::RequestAck a;
      a.vehicle_id(id());
      a.request_id(e.at("request_id").get<std::uint64_t>());
      a.service("supervisor");
      a.accepted(true);
      const std::string why = std::string("switch to ") + conversions::toString(mode) + " scheduled at step " +
                              std::to_string(e.value("step", std::uint64_t{0})) + " (recovered)";
      a.reason(why.substr(0, 127).c_str());
      answered_.remember(textOf(e, "requester"), a.request_id(), a);
    }
    planner_ = std::make_unique<Planner>(std::move(plan), sim::blendSteps(scenario.blend_time, dt_), lookahead_,
                                         p.lockstep());
    probes_.reserve(64);
    const conversions::Limits limits = conversions::limitsOf(scenario);
    states_.rules = conversions::rules<::uvms::PlantState>(limits);
    // Step windows: a forged far-future step neither ends the run nor moves the horizon.
    states_.setLastStep(p.steps());
    if (!p.lockstep()) states_.followNewest(p.stepPeriodNs());
    states_.window().setAhead(rt::kStateAhead);
    p.port<::uvms::PlantState>(rt::kPlantProgressTopic).attach(*this, states_);
    p.port<::uvms::ModeRequest>(rt::kModeRequestTopic).attach(*this, requests_);
    p.port<::uvms::Heartbeat>(rt::kHeartbeatTopic).attach(*this, beats_);
    p.port<::uvms::LoopStats>(rt::kLoopStatsTopic).attach(*this, loop_stats_);
  }

  void start(std::int64_t now) override {
    // A status at once (late-joining tools see the mode, lockstep consumers may begin).
    // After a restart the first one waits for a state: one for step 0 would announce the
    // plan's mode, not the one in force.
    if (!recovered_) {
      planner_->advance(0);
      logNewSwitches();
      publish(0);
    }
    published_promise_ = planner_->promised();
    last_publish_ = now;
    wakeAt(now + kHealthPeriodNs);
  }

  void onSample(rt::InputBase& input, std::int64_t now) override {
    if (&input == &requests_) {
      ::uvms::ModeRequest req;
      while (requests_.pop(req)) handleRequest(req);
    } else if (&input == &beats_) {
      ::uvms::Heartbeat b;
      while (beats_.pop(b)) health_.heard(b.service().c_str(), now, b.step(), b.state(), b.detail().c_str());
    } else if (&input == &loop_stats_) {
      ::uvms::LoopStats s;
      while (loop_stats_.pop(s)) health_.loopStats(s);
    } else if (&input == &states_) {
      ::uvms::PlantState s;
      while (states_.pop(s)) onState(s, now);
    }
  }

  void onWake(std::int64_t now) override {
    // Real time: a status at --status-hz (lockstep publishes with the horizon, onState).
    if (!process().lockstep() && now - last_publish_ >= status_period_ns_) {
      planner_->advance(last_step_);
      logNewSwitches();
      publish(last_step_);
      last_publish_ = now;
    }
    pollHealth(now, false);
    const std::int64_t next = now + kHealthPeriodNs;
    wakeAt(process().lockstep() ? next : std::min(next, last_publish_ + status_period_ns_));
  }

  bool awaitingFinalState() const override { return states_seen_ > 0 && last_step_ + 1 >= process().steps() && !done(); }
  void plantGone() override {
    pollHealth(monoNs(), true);
    final_state_missing_ = true;
    finished_ = true;
    markDone();
  }

  void stats(nlohmann::json& j) const override {
    j["status_withheld"] = status_withheld_;
    nlohmann::json log = nlohmann::json::array();
    const auto& applied = planner_->applied();
    for (std::size_t i = 0; i < applied.size(); ++i) {
      const AppliedSwitch& a = applied[i];
      nlohmann::json e{{"count", a.count},
                       {"step", a.what.step},
                       {"time", static_cast<double>(a.what.step) * dt_},
                       {"from", conversions::toString(a.from)},
                       {"to", conversions::toString(a.what.mode)},
                       {"weight_from", a.weight_from},
                       {"reason", a.what.reason},
                       {"published_at_state", a.revealed_at},
                       {"source", a.what.request ? "request" : "plan"}};
      if (a.what.request) {
        e["request_id"] = a.what.request_id;
        e["requester"] = a.what.requester;
        e["status_latency_us"] = nullptr;
        for (const auto& probe : probes_)
          if (probe.applied_index == i) e["status_latency_us"] = probe.latency_us;
      }
      log.push_back(e);
    }
    const std::string out = process().outDir(index());
    try {
      io::writeFileAtomic(out + "/supervisor.switches.json",
                          nlohmann::json{{"run_id", process().options().run_id},
                                         {"vehicle_id", id()},
                                         {"clock", rt::clockName(process().clock())},
                                         {"switches", log}}
                                  .dump(2) +
                              "\n");
    } catch (const std::exception& e) {
      spdlog::error("cannot write the switch log: {}", e.what());
    }
    j["states"] = states_seen_;
    const auto& e = health_.trackingErrorMax();
    j["tracking"] = {{"checks", health_.trackingChecks()}, {"error_max", {e[0], e[1], e[2], e[3]}}};
    j["last_step"] = last_step_;
    j["completed"] = finished_;
    j["final_state_missing"] = final_state_missing_;
    j["statuses_published"] = published_;
    j["status_write_failures"] = status_failures_;
    j["requests_accepted"] = accepted_;
    j["requests_rejected"] = rejected_;
    // Requests for vehicles this process does not serve: that vehicle's supervisor answers.
    const rt::PortBase* requests = process().portOf(rt::kModeRequestTopic);
    j["requests_other_vehicles_ignored"] = requests != nullptr ? requests->foreign() : 0;
    j["requests_repeated"] = repeated_;
    j["switches"] = planner_->switchCount();
    j["promised_through_step"] = planner_->promised();
    j["state_to_status_us"] = react_.json();
    j["inputs"] = {{"PlantState", states_.json()},     {"ModeRequest", requests_.json()},

                   {"Heartbeat", beats_.json()},     {"LoopStats", loop_stats_.json()}};
  }

 private:
  static constexpr std::int64_t kHealthPeriodNs = rt::kNsPerSec / 4;
  // The promise must outlast one progress period: a status valid through j + W < j + P
  // would hold the mpc at a step the next progress sample cannot reach without it.
  static std::uint64_t horizon(const rt::Process& p, std::uint64_t w) {
    return std::max(w, rt::progressPeriod(p.lockstep(), p.options().rate_hz));
  }
  struct LatencyProbe {
    std::size_t applied_index = 0;  // into planner_->applied()
    double latency_us = 0.0;        // request arrival -> the status announcing it
  };
  void onState(const ::uvms::PlantState& state, std::int64_t now) {
    ++states_seen_;
    health_.plantStep(now, state.step());
    // The mission's trajectory, computed here rather than read from the reference stream:
    // one DDS delivery less per step, and a forged or dead reference cannot hide a drift.
    reference_.step(id(), state.step(), ref_sample_);
    health_.tracking(state.step(), state.q(), ref_sample_.q());
    const std::uint64_t j = std::max(last_step_, state.step());
    const std::uint64_t n = process().steps();
    if (process().lockstep()) {
      // Every state in order; a status when a switch or the horizon needs one.
      const bool changed = planner_->advance(state.step()) > 0;
      logNewSwitches();
      if (changed || planner_->promised() >= published_promise_ + refresh_ || state.step() >= n) {
        publish(state.step());
        published_promise_ = planner_->promised();
        react_.add(rt::usBetween(now, monoNs()));
      }
    } else if (planner_->advance(j) > 0) {
      logNewSwitches();
      publish(j);
      last_publish_ = now;
    }
    last_step_ = j;
    telemetry_.step = j;
    telemetry_.steps = states_seen_;
    progressed();
    if (last_step_ >= n) {
      spdlog::info("final state {} seen: done", last_step_);
      pollHealth(now, true);
      finished_ = true;
      markDone();
    }
  }

  void publish(std::uint64_t j) {
    planner_->fill(id(), j, dt_, status_sample_);
    if (conversions::check(status_sample_)) {  // never sent: a status with an invalid ramp
      if (status_withheld_++ == 0) spdlog::error("step {}: a status with invalid ramp values was withheld", j);
      return;
    }
    if (!status_.tryWrite(status_sample_)) {
      ++status_failures_;
      spdlog::warn("status write refused at step {}", j);
    }
    ++published_;
  }

  void logNewSwitches() {
    const auto& applied = planner_->applied();
    for (; logged_ < applied.size(); ++logged_) {
      const AppliedSwitch& a = applied[logged_];
      spdlog::info("switch #{} at step {} (t = {:.6g} s): {} -> {} ({}), published at state {}", a.count, a.what.step,
                   static_cast<double>(a.what.step) * dt_, conversions::toString(a.from),
                   conversions::toString(a.what.mode), a.what.reason, a.revealed_at);
      // Logged just before the status that announces it is written: the supervisor's part
      // of a switch's latency (the controllers' part is the critical path, in the plant's
      // latency figures; the first command in the new mode is in the recording).
      if (a.what.request) {
        const double us = std::chrono::duration<double, std::micro>(SteadyClock::now() - a.what.arrival).count();
        probes_.push_back(LatencyProbe{logged_, us});
        spdlog::info("switch #{} announced {:.0f} us after the request", a.count, us);
      }
    }
  }

  void ack(const ::uvms::ModeRequest& req, bool accepted, const std::string& reason) {
    ack_sample_.vehicle_id(req.vehicle_id());
    ack_sample_.request_id(req.request_id());
    ack_sample_.service("supervisor");
    ack_sample_.accepted(accepted);
    ack_sample_.reason(reason.substr(0, 127).c_str());
    ack_sample_.assigned_id(0);
    if (!acks_.tryWrite(ack_sample_)) spdlog::warn("ack write refused (request {})", req.request_id());
    (accepted ? accepted_ : rejected_) += 1;
    answered_.remember(req.requester().c_str(), req.request_id(), ack_sample_);
  }

  void handleRequest(const ::uvms::ModeRequest& req) {
    const auto arrival = SteadyClock::now();
    const std::string who = std::string(req.requester().c_str());
    if (const auto* seen = answered_.find(who, req.request_id())) {
      ++repeated_;  // a retry: the same answer, nothing scheduled again
      if (!acks_.tryWrite(*seen)) spdlog::warn("ack write refused (repeated request {})", req.request_id());
      return;
    }
    const auto m = static_cast<int>(req.mode());
    if (m < static_cast<int>(::uvms::MODE_MPC) || m > static_cast<int>(::uvms::MODE_HOLD)) {
      ack(req, false, "unknown mode " + std::to_string(m) + " (allowed: mpc, rmpf, hold)");
      spdlog::warn("rejected request {} from '{}': unknown mode {}", req.request_id(), who, m);
      return;
    }
    if (std::isnan(req.at_time()) || std::isinf(req.at_time())) {
      ack(req, false, "at_time must be finite (or < 0 for now)");
      spdlog::warn("rejected request {} from '{}': at_time not finite", req.request_id(), who);
      return;
    }
    if (planner_->finalMode() == req.mode()) {
      ack(req, true, std::string("already ") + conversions::toString(req.mode()) + ", nothing to do");
      spdlog::info("request {} from '{}': already {}", req.request_id(), who, conversions::toString(req.mode()));
      return;
    }
    PlannedSwitch sw;
    sw.mode = req.mode();
    sw.request = true;
    sw.request_id = req.request_id();
    sw.requester = who;
    sw.arrival = arrival;
    sw.reason = "request " + std::to_string(req.request_id()) + " from " + who;
    const std::uint64_t step = planner_->schedule(sw, req.at_time(), dt_);
    appendJournal(sw, step);
    // An --at that is already past (or inside a ramp still running) is said, not hidden.
    std::string when = " (t = " + formatTime(static_cast<double>(step) * dt_) + " s";
    if (req.at_time() >= 0.0) {
      const long at = sim::stepOfTime(req.at_time(), dt_);
      if (at <= static_cast<long>(planner_->current()))
        when += "; --at " + formatTime(req.at_time()) + " s is in the past: now step " +
                std::to_string(planner_->current());
      else if (at < static_cast<long>(step))
        when += "; --at " + formatTime(req.at_time()) + " s is before the first free step";
    }
    ack(req, true, std::string("switch to ") + conversions::toString(req.mode()) + " scheduled at step " +
                       std::to_string(step) + when + ")");
    spdlog::info("request {} from '{}': {} scheduled at step {} (t = {:.6g} s)", req.request_id(), who,
                 conversions::toString(req.mode()), step, static_cast<double>(step) * dt_);
  }

  // Real time: the requests accepted in this run, so a restarted instance (same --out and
  // --run-id) replays them and its ramps come out identical.
  void appendJournal(const PlannedSwitch& sw, std::uint64_t step) {
    if (process().lockstep()) return;
    journal_.push_back({{"step", step},
                        {"mode", conversions::toString(sw.mode)},
                        {"request_id", sw.request_id},
                        {"requester", sw.requester},
                        {"reason", sw.reason}});
    try {
      io::writeFileAtomic(journal_path_, nlohmann::json{{"run_id", process().options().run_id},
                                                        {"vehicle_id", id()},
                                                        {"requests", journal_}}
                                                 .dump(2) +
                                             "\n");
    } catch (const std::exception& e) {
      spdlog::error("cannot write the journal: {}", e.what());
    }
  }

  void pollHealth(std::int64_t now, bool force) {
    if (!force && now < next_health_) return;
    next_health_ = now + kHealthPeriodNs;
    health_.evaluate(now, health_sample_);
    health_sample_.vehicle_id(id());
    health_sample_.seq(health_sample_.seq() + 1);
    health_sample_.wall_time_ns(rt::wallNs());
    health_sample_.mode(planner_->mode());
    health_sample_.t(static_cast<double>(health_sample_.step()) * dt_);
    if (!health_writer_.tryWrite(health_sample_)) spdlog::warn("health write refused");
    if (health_.unhealthy() != last_unhealthy_) {
      if (health_.unhealthy().empty())
        spdlog::info("health: every service alive and progressing");
      else
        spdlog::warn("health: {}", health_.unhealthy());
      last_unhealthy_ = health_.unhealthy();
    }
  }

  std::uint64_t status_withheld_ = 0;
  rt::EventInput<::uvms::PlantState> states_;
  rt::EventInput<::uvms::ModeRequest> requests_;
  rt::EventInput<::uvms::Heartbeat> beats_;
  rt::EventInput<::uvms::LoopStats> loop_stats_;
  rt::Writer<::uvms::SupervisorStatus>& status_;
  rt::Writer<::uvms::RequestAck>& acks_;
  rt::Writer<::uvms::HealthStatus>& health_writer_;
  double dt_;
  std::uint64_t lookahead_;
  std::uint64_t refresh_;
  std::int64_t status_period_ns_;
  std::string journal_path_;
  nlohmann::json journal_;
  HealthTable health_;
  std::unique_ptr<Planner> planner_;
  bool recovered_ = false;
  std::size_t logged_ = 0;
  std::vector<LatencyProbe> probes_;
  reference::ReferenceStep reference_;
  ::uvms::Reference ref_sample_;
  rt::AnsweredRequests answered_;
  ::uvms::SupervisorStatus status_sample_;
  ::uvms::RequestAck ack_sample_;
  ::uvms::HealthStatus health_sample_;
  std::string last_unhealthy_;
  std::int64_t next_health_ = 0;
  std::int64_t last_publish_ = 0;
  std::uint64_t published_promise_ = 0;
  std::uint64_t states_seen_ = 0;
  std::uint64_t last_step_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t status_failures_ = 0;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t repeated_ = 0;
  bool finished_ = false;
  bool final_state_missing_ = false;
  rt::SampleSet react_;
};

// The plan of the scenario (or --mode-plan).
std::vector<PlannedSwitch> basePlan(const sim::Scenario& scenario, const std::string& text) {
  const double dt = scenario.dt;
  if (!text.empty()) return parseModePlan(text, dt);  // std::invalid_argument: exit 2
  std::vector<long> steps;
  try {
    steps = sim::planSwitchSteps(scenario.mode_plan, dt);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("scenario ") + e.what());
  }
  std::vector<PlannedSwitch> plan;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    PlannedSwitch sw;
    sw.step = static_cast<std::uint64_t>(steps[i]);
    sw.mode = toIdl(scenario.mode_plan.switches[i].mode);
    sw.reason = "plan t=" + std::to_string(scenario.mode_plan.switches[i].time);
    plan.push_back(sw);
  }
  return plan;
}

// Real-time restart: the requests accepted earlier in this run (same --out, --run-id), merged
// into the plan after every plan switch of the same step (as Planner::schedule put them).
nlohmann::json loadJournal(const std::string& path, const std::string& run_id, std::uint32_t vehicle,
                           std::vector<PlannedSwitch>& plan) {
  nlohmann::json entries = nlohmann::json::array();
  std::ifstream in(path);
  if (!in) return entries;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  const bool ours = j.is_object() && textOf(j, "run_id") == run_id && j.contains("vehicle_id") &&
                    j.at("vehicle_id").is_number_unsigned() && j.at("vehicle_id").get<std::uint64_t>() == vehicle &&
                    j.contains("requests") && j.at("requests").is_array();
  if (!ours) {
    spdlog::info("{}: not this run's journal (run id, vehicle), starting fresh", path);
    return entries;
  }
  for (const auto& e : j.at("requests")) {
    ::uvms::Mode mode;
    if (!e.is_object() || !e.contains("step") || !e.at("step").is_number_unsigned() ||
        !conversions::modeFromString(textOf(e, "mode"), mode))
      throw std::invalid_argument(path + ": malformed entry " + e.dump() + " (move the file away)");
    PlannedSwitch sw;
    sw.step = e.at("step").get<std::uint64_t>();
    sw.mode = mode;
    sw.reason = textOf(e, "reason") + " (recovered)";
    auto it = std::upper_bound(plan.begin(), plan.end(), sw.step,
                               [](std::uint64_t st, const PlannedSwitch& q) { return st < q.step; });
    plan.insert(it, sw);
    entries.push_back(e);
  }
  spdlog::warn("restart: replayed {} accepted request(s) from {}", entries.size(), path);
  return entries;
}

}  // namespace

runtime::ServiceInfo SupervisorService::info() const {
  return {"supervisor", "uvms-supervisor: mode plan and mode requests -> SupervisorStatus; health of its services",
          runtime::Path::kOffPath};
}

void SupervisorService::addOptions(runtime::CommandLine& cl) {
  cl.app().add_option("--mode-plan", options_.mode_plan, "Switches TIME:MODE,... e.g. 0:mpc,10:rmpf (default: the scenario's)");
  cl.app().add_option("--lookahead", options_.lookahead_text, "Lockstep horizon W [steps] (default 8; at least one progress period)");
  cl.app().add_option("--status-hz", options_.status_hz_text, "Real-time status rate [Hz] (default 10)");
  cl.check([this] {
    options_.lookahead = runtime::parseUnsigned("--lookahead", options_.lookahead_text, 1, 10000);
    options_.status_hz = runtime::parseNumber("--status-hz", options_.status_hz_text, 0.0, 1000.0, true);
  });
}

void SupervisorService::configure(runtime::Process& process) {
  scenario_ = conversions::loadScenario(process.options().scenario);
  process.setRun(static_cast<std::uint64_t>(scenario_.steps()), scenario_.dt);
  const std::vector<PlannedSwitch> plan = basePlan(scenario_, options_.mode_plan);
  for (std::size_t i = 0; i < process.vehicleCount(); ++i) {
    plans_.push_back(plan);
    journals_.push_back(nlohmann::json::array());
    if (!process.lockstep())
      journals_.back() = loadJournal(process.outDir(i) + "/supervisor.journal.json", process.options().run_id,
                                     process.vehicleId(i), plans_.back());
  }
}

void SupervisorService::open(runtime::Process& process) {
  process.writer<::uvms::SupervisorStatus>(runtime::kSupervisorStatusTopic);
  process.writer<::uvms::RequestAck>(runtime::kRequestAckTopic);
  process.writer<::uvms::HealthStatus>(runtime::kHealthStatusTopic);
  process.port<::uvms::PlantState>(runtime::kPlantProgressTopic);
  process.port<::uvms::ModeRequest>(runtime::kModeRequestTopic);
  process.port<::uvms::Heartbeat>(runtime::kHeartbeatTopic);
  process.port<::uvms::LoopStats>(runtime::kLoopStatsTopic);
}

std::unique_ptr<runtime::Vehicle> SupervisorService::makeVehicle(runtime::Process& process, std::size_t index) {
  return std::make_unique<SupervisorVehicle>(process, index, scenario_, options_, plans_.at(index),
                                             journals_.at(index));
}

}  // namespace uvms::supervisor
