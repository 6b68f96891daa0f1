#include "supervisor_service.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <fstream>

#include <spdlog/spdlog.h>

#include <uvms/dds/conversions.hpp>
#include <uvms/sim/mode_schedule.hpp>

namespace uvms::supervisor {

using namespace std::chrono_literals;

namespace {
::uvms::Mode toIdl(sim::Mode m) { return m == sim::Mode::kRmpf ? ::uvms::MODE_RMPF : ::uvms::MODE_MPC; }
}  // namespace

void SupervisorService::configure(svc::Context& ctx) {
  const double dt = ctx.scenario.dt;
  if (opts_.lookahead < 1 || opts_.lookahead > 10000)
    throw svc::UsageError("--lookahead: must be 1..10000 steps (got " +
                          std::to_string(opts_.lookahead) + ")");
  if (!(std::isfinite(opts_.status_hz) && opts_.status_hz > 0.0 && opts_.status_hz <= 1000.0))
    throw svc::UsageError("--status-hz: must be in (0, 1000]");
  std::vector<PlannedSwitch> plan;
  if (!opts_.mode_plan.empty()) {
    try {
      plan = parseModePlan(opts_.mode_plan, dt);
    } catch (const std::invalid_argument& e) {
      throw svc::UsageError(e.what());
    }
  } else {
    std::vector<long> steps;
    try {
      steps = sim::planSwitchSteps(ctx.scenario.mode_plan, dt);
    } catch (const std::invalid_argument& e) {
      throw svc::UsageError(std::string("scenario ") + e.what());
    }
    for (std::size_t i = 0; i < steps.size(); ++i) {
      PlannedSwitch sw;
      sw.step = static_cast<std::uint64_t>(steps[i]);
      sw.mode = toIdl(ctx.scenario.mode_plan.switches[i].mode);
      sw.reason = "plan t=" + std::to_string(ctx.scenario.mode_plan.switches[i].time);
      plan.push_back(sw);
    }
  }
  if (ctx.clock == svc::Clock::kRealtime) loadJournal(ctx, plan);
  planner_ = std::make_unique<Planner>(std::move(plan), sim::blendSteps(ctx.scenario.blend_time, dt),
                                       opts_.lookahead, ctx.clock == svc::Clock::kLockstep);
  probes_.reserve(64);
}

namespace {
// Field of a journal object, or "" / fallback (no json::value(): GCC warns through it).
std::string textOf(const nlohmann::json& o, const char* key) {
  const auto it = o.find(key);
  return it != o.end() && it->is_string() ? it->get<std::string>() : std::string();
}
}  // namespace

void SupervisorService::loadJournal(svc::Context& ctx, std::vector<PlannedSwitch>& plan) {
  const std::string path = ctx.outPath("supervisor.journal.json");
  std::ifstream in(path);
  if (!in) return;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  const bool ours = j.is_object() && textOf(j, "run_id") == ctx.options.run_id &&
                    j.contains("vehicle_id") && j.at("vehicle_id").is_number_unsigned() &&
                    j.at("vehicle_id").get<std::uint64_t>() == ctx.options.vehicle_id &&
                    j.contains("requests") && j.at("requests").is_array();
  if (!ours) {
    spdlog::info("{}: not this run's journal (run id, vehicle), starting fresh", path);
    return;
  }
  for (const auto& e : j.at("requests")) {
    ::uvms::Mode mode;
    if (!e.is_object() || !e.contains("step") || !e.at("step").is_number_unsigned() ||
        !dds::mode_from_string(textOf(e, "mode"), mode))
      throw svc::UsageError(path + ": malformed entry " + e.dump() + " (move the file away)");
    PlannedSwitch sw;
    sw.step = e.at("step").get<std::uint64_t>();
    sw.mode = mode;
    sw.reason = textOf(e, "reason") + " (recovered)";
    // After every plan switch of the same step, as Planner::schedule put it.
    auto it = std::upper_bound(plan.begin(), plan.end(), sw.step,
                               [](std::uint64_t st, const PlannedSwitch& q) { return st < q.step; });
    plan.insert(it, sw);
    journal_.push_back(e);
    // A requester still retrying a request the old instance accepted gets its ack again.
    if (e.contains("request_id") && e.at("request_id").is_number_unsigned()) {
      ::uvms::RequestAck a;
      a.vehicle_id(ctx.options.vehicle_id);
      a.request_id(e.at("request_id").get<std::uint64_t>());
      a.service("supervisor");
      a.accepted(true);
      const std::string why = std::string("switch to ") + dds::to_string(mode) +
                              " scheduled at step " + std::to_string(sw.step) + " (recovered)";
      a.reason(why.substr(0, 127).c_str());
      answered_.remember(textOf(e, "requester"), a.request_id(), a);
    }
  }
  recovered_ = true;
  spdlog::warn("restart: replayed {} accepted request(s) from {}", journal_.size(), path);
}

void SupervisorService::appendJournal(svc::Context& ctx, const PlannedSwitch& sw,
                                      std::uint64_t step) {
  if (ctx.clock != svc::Clock::kRealtime) return;
  journal_.push_back({{"step", step},
                      {"mode", dds::to_string(sw.mode)},
                      {"request_id", sw.request_id},
                      {"requester", sw.requester},
                      {"reason", sw.reason}});
  svc::writeJsonFile(ctx.outPath("supervisor.journal.json"),
                     nlohmann::json{{"run_id", ctx.options.run_id},
                                    {"vehicle_id", ctx.options.vehicle_id},
                                    {"requests", journal_}});
}

void SupervisorService::open(svc::Context& ctx) {
  auto& p = *ctx.participant;
  state_ = std::make_unique<dds::Reader<::uvms::PlantState>>(p, dds::kPlantStateTopic,
                                                             dds::ReaderOptions{dds::kLockstepFifo, ctx.waker});
  requests_ = std::make_unique<dds::Reader<::uvms::ModeRequest>>(
      p, dds::kModeRequestTopic, dds::ReaderOptions{16, ctx.waker});
  // The health table watches these two writers' liveliness: the leased reader profile.
  commands_ = std::make_unique<dds::Reader<::uvms::ActuatorCommand>>(
      p, dds::kActuatorCommandTopic,
      dds::ReaderOptions{dds::kLockstepFifo, ctx.waker, 8, dds::profile::kLockstepWatched});
  status_ = std::make_unique<dds::Writer<::uvms::SupervisorStatus>>(p, dds::kSupervisorStatusTopic);
  acks_ = std::make_unique<dds::Writer<::uvms::RequestAck>>(p, dds::kRequestAckTopic);
  vehicle_id_ = ctx.options.vehicle_id;
  // Health: heartbeats (plant, reference, disturbance), the output streams of the two
  // services without one (mpc: commands, above; fuzzy: compensation) and the references
  // for the tracking error.
  health_ = std::make_unique<HealthTable>(
      std::vector<HealthTable::Expected>{{"plant", LivenessSource::kHeartbeat},
                                         {"reference", LivenessSource::kHeartbeat},
                                         {"disturbance", LivenessSource::kHeartbeat},
                                         {"mpc", LivenessSource::kStream},
                                         {"fuzzy", LivenessSource::kStream}},
      HealthWindows{});
  beats_ = std::make_unique<dds::Reader<::uvms::Heartbeat>>(p, dds::kHeartbeatTopic,
                                                            dds::ReaderOptions{64, ctx.waker});
  loop_stats_ = std::make_unique<dds::Reader<::uvms::LoopStats>>(
      p, dds::kLoopStatsTopic, dds::ReaderOptions{64, ctx.waker});
  comps_ = std::make_unique<dds::Reader<::uvms::Compensation>>(
      p, dds::kCompensationTopic,
      dds::ReaderOptions{dds::kLockstepFifo, ctx.waker, 8, dds::profile::kLockstepWatched});
  refs_ = std::make_unique<dds::Reader<::uvms::Reference>>(p, dds::kReferenceTopic,
                                                           dds::ReaderOptions{dds::kLockstepFifo, ctx.waker});
  health_writer_ = std::make_unique<dds::Writer<::uvms::HealthStatus>>(p, dds::kHealthStatusTopic);
}

namespace {
std::int64_t monoNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             svc::SteadyClock::now().time_since_epoch())
      .count();
}
}  // namespace

void SupervisorService::healthState(const ::uvms::PlantState& state) {
  health_->plantStep(monoNs(), state.step());
  if (const auto* q_ref = ref_q_.get(state.step())) health_->tracking(state.step(), state.q(), *q_ref);
}

void SupervisorService::pollHealth(svc::Context& ctx, bool force) {
  const std::uint32_t me = ctx.options.vehicle_id;
  const std::int64_t now = monoNs();
  ::uvms::Heartbeat b;
  while (beats_->pop(b))
    if (b.vehicle_id() == me)
      health_->heard(b.service().c_str(), now, b.step(), b.state(), b.detail().c_str());
  ::uvms::LoopStats ls;
  while (loop_stats_->pop(ls))
    if (ls.vehicle_id() == me) health_->loopStats(ls);
  ::uvms::Compensation c;
  while (comps_->pop(c))
    if (c.vehicle_id() == me) health_->heard("fuzzy", now, c.step(), ::uvms::SERVICE_RUNNING, "");
  ::uvms::Reference r;
  while (refs_->pop(r))
    if (r.vehicle_id() == me && dds::all_finite(r)) (void)ref_q_.put(r.step(), r.q(), last_step_);
  health_->writersAlive("mpc", commands_->counters().writers_alive);
  health_->writersAlive("fuzzy", comps_->counters().writers_alive);
  const auto t = svc::SteadyClock::now();
  if (!force && t < next_health_) return;
  next_health_ = t + std::chrono::milliseconds(250);
  health_->evaluate(now, health_sample_);
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  health_sample_.vehicle_id(me);
  health_sample_.seq(health_sample_.seq() + 1);
  health_sample_.wall_time_ns(static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL +
                              static_cast<std::uint64_t>(ts.tv_nsec));
  health_sample_.mode(planner_->mode());
  health_sample_.t(static_cast<double>(health_sample_.step()) * ctx.scenario.dt);
  if (!health_writer_->write(health_sample_)) spdlog::warn("health write refused");
  if (health_->unhealthy() != last_unhealthy_) {
    if (health_->unhealthy().empty())
      spdlog::info("health: every service alive and progressing");
    else
      spdlog::warn("health: {}", health_->unhealthy());
    last_unhealthy_ = health_->unhealthy();
  }
}

void SupervisorService::publish(svc::Context& ctx, std::uint64_t j) {
  planner_->fill(ctx.options.vehicle_id, j, ctx.scenario.dt, status_sample_);
  if (!status_->write(status_sample_)) spdlog::warn("status write refused at step {}", j);
  ++published_;
}

void SupervisorService::logNewSwitches(svc::Context& ctx) {
  const auto& applied = planner_->applied();
  for (; logged_ < applied.size(); ++logged_) {
    const AppliedSwitch& a = applied[logged_];
    spdlog::info("switch #{} at step {} (t = {:.6g} s): {} -> {} ({}), published at state {}",
                 a.count, a.what.step, static_cast<double>(a.what.step) * ctx.scenario.dt,
                 dds::to_string(a.from), dds::to_string(a.what.mode), a.what.reason,
                 a.revealed_at);
    if (a.what.request) probes_.push_back(LatencyProbe{logged_, false, 0.0, 0});
  }
}

void SupervisorService::ack(const ::uvms::ModeRequest& req, bool accepted,
                            const std::string& reason) {
  ack_sample_.vehicle_id(req.vehicle_id());
  ack_sample_.request_id(req.request_id());
  ack_sample_.service("supervisor");
  ack_sample_.accepted(accepted);
  ack_sample_.reason(reason.substr(0, 127).c_str());
  ack_sample_.assigned_id(0);
  if (!acks_->write(ack_sample_)) spdlog::warn("ack write refused (request {})", req.request_id());
  (accepted ? accepted_ : rejected_) += 1;
  answered_.remember(req.requester().c_str(), req.request_id(), ack_sample_);
}

void SupervisorService::handleRequest(svc::Context& ctx, const ::uvms::ModeRequest& req) {
  const auto arrival = svc::SteadyClock::now();
  const std::string who = std::string(req.requester().c_str());
  if (req.vehicle_id() != ctx.options.vehicle_id) {
    // Several vehicles share one domain, each with its own supervisor: a request for
    // another vehicle is that vehicle's supervisor's to answer, so it is ignored (no ack:
    // a rejection from here would race with the real answer).
    ++ignored_;
    spdlog::debug("ignored request {} from '{}' for vehicle {}", req.request_id(), who,
                  req.vehicle_id());
    return;
  }
  if (const auto* seen = answered_.find(who, req.request_id())) {
    ++repeated_;  // a retry: the same answer, nothing scheduled again
    if (!acks_->write(*seen))
      spdlog::warn("ack write refused (repeated request {})", req.request_id());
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
    ack(req, true, std::string("already ") + dds::to_string(req.mode()) + ", nothing to do");
    spdlog::info("request {} from '{}': already {}", req.request_id(), who, dds::to_string(req.mode()));
    return;
  }
  PlannedSwitch sw;
  sw.mode = req.mode();
  sw.request = true;
  sw.request_id = req.request_id();
  sw.requester = who;
  sw.arrival = arrival;
  sw.reason = "request " + std::to_string(req.request_id()) + " from " + who;
  const std::uint64_t step = planner_->schedule(sw, req.at_time(), ctx.scenario.dt);
  appendJournal(ctx, sw, step);
  ack(req, true, std::string("switch to ") + dds::to_string(req.mode()) + " scheduled at step " +
                     std::to_string(step));
  spdlog::info("request {} from '{}': {} scheduled at step {} (t = {:.6g} s)", req.request_id(), who,
               dds::to_string(req.mode()), step, static_cast<double>(step) * ctx.scenario.dt);
}

void SupervisorService::checkCommands() {
  ::uvms::ActuatorCommand cmd;
  while (commands_->pop(cmd)) {
    if (cmd.vehicle_id() == vehicle_id_)
      health_->heard("mpc", monoNs(), cmd.step(), ::uvms::SERVICE_RUNNING, "");
    for (auto& probe : probes_) {
      if (probe.done) continue;
      const AppliedSwitch& a = planner_->applied()[probe.applied_index];
      if (cmd.mode() == a.what.mode && cmd.step() >= a.what.step) {
        probe.done = true;
        probe.command_step = cmd.step();
        probe.latency_us = svc::microsBetween(a.what.arrival, svc::SteadyClock::now());
        spdlog::info("switch #{} reached the commands at step {}: {:.0f} us after the request",
                     a.count, cmd.step(), probe.latency_us);
      }
    }
  }
}

int SupervisorService::run(svc::Context& ctx) {
  const auto n = static_cast<std::uint64_t>(ctx.scenario.steps());
  const bool lockstep = ctx.clock == svc::Clock::kLockstep;
  const auto status_period = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(1.0 / opts_.status_hz));
  // Status at start (late-joining tools see the mode at once; lockstep consumers may begin).
  // After a restart (journal replayed) the first status waits for a state: one for step 0
  // would announce the plan's mode, not the one in force.
  if (!recovered_) {
    planner_->advance(0);
    logNewSwitches(ctx);
    publish(ctx, 0);
  }
  auto last_publish = svc::SteadyClock::now();
  // Lockstep: the status of state j promises the ramps through j + W (W = --lookahead), so
  // consumers need a new one only every W/2 states (or when a switch is put in force), and
  // this loop wakes once per W/2 states, not for every state and command: a thread wake-up
  // costs more CPU here than the status itself (docs/performance.md). W = 1: every state.
  const std::uint64_t refresh = std::max<std::uint64_t>(1, opts_.lookahead / 2);
  std::uint64_t published_promise = planner_->promised();

  ::uvms::PlantState state;
  ::uvms::ModeRequest req;
  while (!ctx.stopRequested()) {
    if (lockstep)
      ctx.waker->wait_for(20ms, [&] {
        // Every state again once the promise published is about to run out (a horizon
        // capped before a switch not yet revealed).
        const std::size_t q = state_->queued();
        return q >= refresh || (q > 0 && published_promise <= last_step_ + refresh) ||
               requests_->queued() > 0;
      });
    else
      ctx.waker->wait_for(10ms, [&] {
        return state_->queued() > 0 || requests_->queued() > 0 || commands_->queued() > 0;
      });
    while (requests_->pop(req)) handleRequest(ctx, req);
    checkCommands();
    bool changed = false;
    bool have_state = false;
    std::uint64_t newest = last_step_;
    while (state_->pop(state)) {
      if (state.vehicle_id() != ctx.options.vehicle_id) continue;
      const auto arrival = svc::SteadyClock::now();
      ++states_;
      healthState(state);
      have_state = true;
      newest = std::max(newest, state.step());
      if (lockstep) {  // every state in order; a status when a switch or the horizon needs one
        changed = planner_->advance(state.step()) > 0;
        logNewSwitches(ctx);
        if (changed || planner_->promised() >= published_promise + refresh ||
            state.step() >= n) {
          publish(ctx, state.step());
          published_promise = planner_->promised();
          react_.add(svc::microsBetween(arrival, svc::SteadyClock::now()));
        }
        if (state.step() >= n) break;
      }
    }
    if (!lockstep) {
      changed = planner_->advance(newest) > 0;
      logNewSwitches(ctx);
      const auto now = svc::SteadyClock::now();
      if (changed || now - last_publish >= status_period) {
        publish(ctx, newest);
        last_publish = now;
      }
    }
    (void)have_state;
    pollHealth(ctx, false);
    last_step_ = newest;
    if (last_step_ >= n && states_ > 0) {
      spdlog::info("final state {} seen: done", last_step_);
      checkCommands();
      pollHealth(ctx, true);
      finished_run_ = true;
      break;
    }
    if (plant_gone_.check(states_ > 0 && last_step_ + 1 >= n,
                          [&] { return state_->matched(); })) {
      dds::log_plant_gone(last_step_, plant_gone_);
      checkCommands();
      pollHealth(ctx, true);
      finished_run_ = true;
      final_state_missing_ = true;
      break;
    }
  }
  return svc::kExitOk;
}

void SupervisorService::finish(svc::Context& ctx) {
  nlohmann::json log = nlohmann::json::array();
  const auto& applied = planner_->applied();
  for (std::size_t i = 0; i < applied.size(); ++i) {
    const AppliedSwitch& a = applied[i];
    nlohmann::json e{{"count", a.count},
                     {"step", a.what.step},
                     {"time", static_cast<double>(a.what.step) * ctx.scenario.dt},
                     {"from", dds::to_string(a.from)},
                     {"to", dds::to_string(a.what.mode)},
                     {"weight_from", a.weight_from},
                     {"reason", a.what.reason},
                     {"published_at_state", a.revealed_at},
                     {"source", a.what.request ? "request" : "plan"}};
    if (a.what.request) {
      e["request_id"] = a.what.request_id;
      e["requester"] = a.what.requester;
      e["latency_us"] = nullptr;
      for (const auto& probe : probes_)
        if (probe.applied_index == i && probe.done) {
          e["latency_us"] = probe.latency_us;
          e["first_command_step"] = probe.command_step;
        }
    }
    log.push_back(e);
  }
  svc::writeJsonFile(ctx.outPath("supervisor.switches.json"),
                     nlohmann::json{{"run_id", ctx.options.run_id},
                                    {"vehicle_id", ctx.options.vehicle_id},
                                    {"clock", svc::clockName(ctx.clock)},
                                    {"switches", log}});
  svc::writeJsonFile(ctx.outPath("supervisor.stats.json"),
                     nlohmann::json{{"service", "supervisor"},
                                    {"run_id", ctx.options.run_id},
                                    {"clock", svc::clockName(ctx.clock)},
                                    {"states", states_},
                                    {"last_step", last_step_},
                                    {"completed", finished_run_},
                                    {"final_state_missing", final_state_missing_},
                                    {"statuses_published", published_},
                                    {"status_write_failures", status_->failures()},
                                    {"requests_accepted", accepted_},
                                    {"requests_rejected", rejected_},
                                    {"requests_other_vehicles_ignored", ignored_},
                                    {"requests_repeated", repeated_},
                                    {"switches", planner_->switchCount()},
                                    {"promised_through_step", planner_->promised()},
                                    {"state_to_status_us", react_.json()}});
}

}  // namespace uvms::supervisor
