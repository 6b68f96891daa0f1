#include "plant_service.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <uvms/conversions/conversions.hpp>
#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/scenario.hpp>
#include <uvms/runtime/progress.hpp>
#include <uvms/runtime/step_vehicle.hpp>
#include <uvms/runtime/time.hpp>

#include "plant_step.hpp"

namespace uvms::plant_service {

namespace {

namespace rt = runtime;
using rt::monoNs;
using rt::usBetween;

constexpr std::size_t kPublishRing = 4096;  // publish times kept for latency matching
constexpr std::size_t kMaxEpisodes = 256;   // hold episodes kept for the stats file
constexpr std::uint64_t kRejoinSteps = 2;   // a command this many steps old still rejoins

/// Counts of guardInput verdicts, for the stats file.
struct Guard {
  std::uint64_t accepted = 0;
  std::uint64_t saturated = 0;
  void count(const plant::Vec4& in, const plant::Vec4& limit) {
    plant::Vec4 out;
    (guardInput(in, limit, out) == InputVerdict::kSaturated ? saturated : accepted) += 1;
  }
  nlohmann::json json(std::uint64_t rejected) const {
    return {{"accepted", accepted}, {"saturated", saturated}, {"rejected_non_finite", rejected}};
  }
};

class PlantVehicle final : public rt::StepVehicle {
 public:
  PlantVehicle(rt::Process& p, std::size_t index, const sim::Scenario& scenario, const PlantOptions& o)
      : StepVehicle(p, index),
        command_("ActuatorCommand"),
        disturbance_("DisturbanceApplied"),
        command_events_("ActuatorCommand", 1024),
        disturbance_events_("DisturbanceApplied", 1024),
        future_disturbance_("DisturbanceApplied", 256),
        out_(*this, p.writer<::uvms::PlantState>(rt::kPlantStateTopic), conversions::rules<::uvms::PlantState>()),
        progress_(*this, p.writer<::uvms::PlantState>(rt::kPlantProgressTopic),
                  conversions::rules<::uvms::PlantState>()),
        progress_period_(rt::progressPeriod(p.lockstep(), p.options().rate_hz)),
        step_(scenario),
        safety_(scenario.safety),
        pace_period_ns_(o.pace > 0.0 ? scenario.dt * 1e9 / o.pace : 0.0),
        publish_ns_(kPublishRing, 0) {
    episodes_.reserve(kMaxEpisodes);
    command_.rules = command_events_.rules = conversions::rules<::uvms::ActuatorCommand>();
    disturbance_.rules = disturbance_events_.rules = conversions::rules<::uvms::DisturbanceApplied>();
    auto& commands = p.port<::uvms::ActuatorCommand>(rt::kActuatorCommandTopic);
    auto& disturbances = p.port<::uvms::DisturbanceApplied>(rt::kDisturbanceAppliedTopic);
    if (p.lockstep()) {
      commands.attach(*this, command_);
      disturbances.attach(*this, disturbance_);
      join().need(command_);
      join().need(disturbance_);
      telemetry_.latency = &latency_;
    } else {
      // Real time: the tick sorts what came since the last one (old, current, ahead).
      commands.attach(*this, command_events_);
      disturbances.attach(*this, disturbance_events_);
      telemetry_.latency = &latency_;
      telemetry_.jitter = &jitter_;
    }
  }

  // ---- lockstep

  void start(std::int64_t) override {
    if (!process().lockstep()) return;  // real time: the start gate published state 0
    publishState(0);
    t0_ = publish_ns_[0];
  }
  void onSample(rt::InputBase&, std::int64_t now) override {
    if (process().lockstep()) advance(now);
  }
  void onWake(std::int64_t now) override {
    if (paced_pending_ && now >= paced_at_) {
      paced_pending_ = false;
      publishNext();
    }
    if (paced_pending_) {
      wakeAt(paced_at_);
      return;
    }
    advance(now);
  }

  // ---- real time

  /// Publishes state 0 (the start gate, before the clock starts).
  void publishInitial() { publishState(0); }
  bool heardCommand() const { return command_events_.any() || any_cmd_; }
  bool heardDisturbance() const { return disturbance_events_.any() || any_dist_; }
  void clockStarted(std::int64_t t0) {
    t0_ = t0;
    last_fresh_ns_ = t0;  // no command within the timeout of the clock's start holds too
  }

  void tick(std::uint64_t k, std::int64_t now, std::int64_t) override {
    if (k > process().steps()) return;
    const std::uint64_t s = k - 1;  // the step integrated now, from state s to state k
    takeCommands(s);
    takeDisturbances(s);
    updateFailsafe(now, s);
    step_.step(s, tau_raw_, dist_, in_hold_);
    publishState(k);
    telemetry_.steps = k;
    telemetry_.step = k;
    progressed();
    if (k >= process().steps()) markDone();
  }

  bool awaitingFinalState() const override { return false; }  // it writes the final state

  void stats(nlohmann::json& j) const override {
    const bool realtime = !process().lockstep();
    j["steps"] = telemetry_.steps;
    j["completed"] = last_step_ == process().steps();
    j["last_state_step"] = last_step_;
    j["late"] = telemetry_.late;
    j["missing"] = telemetry_.missing;
    j["deadline_misses"] = telemetry_.deadline_misses;
    // Real time: steps never integrated because the plant was paused (resumed from now).
    j["pauses"] = process().pauses();
    j["skipped_steps"] = process().skippedTicks();
    j["stale"] = stale_ + command_.rejected().count(rt::Reject::kStale) + disturbance_.rejected().count(rt::Reject::kStale);
    j["duplicates"] = duplicates_ + command_.rejected().count(rt::Reject::kDuplicate) +
                      disturbance_.rejected().count(rt::Reject::kDuplicate);
    j["dropped_too_far_ahead"] = too_far_ + command_.rejected().count(rt::Reject::kOutOfWindow) +
                                 disturbance_.rejected().count(rt::Reject::kOutOfWindow);
    const auto& cmd_in = realtime ? static_cast<const rt::InputBase&>(command_events_) : command_;
    const auto& dist_in = realtime ? static_cast<const rt::InputBase&>(disturbance_events_) : disturbance_;
    j["commands"] = cmd_guard_.json(cmd_in.rejected().count(rt::Reject::kNonFinite));
    j["disturbances"] = dist_guard_.json(dist_in.rejected().count(rt::Reject::kNonFinite));
    nlohmann::json episodes = nlohmann::json::array();
    const std::int64_t end_ns = monoNs();
    for (const HoldEpisode& e : episodes_)
      episodes.push_back({{"start_step", e.start_step},
                          {"end_step", e.ended ? nlohmann::json(e.end_step) : nlohmann::json(nullptr)},
                          {"detection_ms", e.detection_ms},
                          {"duration_ms", e.ended ? e.duration_ms : static_cast<double>(end_ns - e.start_ns) * 1e-6}});
    j["failsafe"] = {{"command_timeout_s", safety_.command_timeout},
                     {"hold_episodes", episodes_.size()},
                     {"hold_steps", hold_steps_},
                     {"in_hold_at_end", in_hold_},
                     {"episodes", episodes}};
    j["commands_received"] = cmd_in.received();
    j["disturbances_received"] = dist_in.received();
    j["state_write_failures"] = out_.dropped();
    j["progress"] = {{"period_steps", progress_period_}, {"published", progress_sent_},
                     {"write_failures", progress_.dropped()}};
    j["deferred_writes"] = out_.deferred();
    j["latency_state_to_command"] = latency_.json();
    j["period_jitter"] = realtime ? jitter_.json() : nlohmann::json(nullptr);
    j["step_time"] = realtime ? nlohmann::json(nullptr) : step_time_.json();
    if (realtime) j["rate_hz"] = process().options().rate_hz;
    else j["pace"] = pace_period_ns_ > 0.0 ? process().dt() * 1e9 / pace_period_ns_ : 0.0;
    const plant::State& x = step_.state();
    j["final_state"] = {{"q", {x.q[0], x.q[1], x.q[2], x.q[3]}}, {"qd", {x.qd[0], x.qd[1], x.qd[2], x.qd[3]}}};
    if (process().lockstep()) j["join"] = join().json();
  }

  void finish() override {
    if (last_step_ == process().steps())
      spdlog::info("published PlantState({}): end of scenario", last_step_);
    else
      spdlog::info("stopped after PlantState({}) of {}", last_step_, process().steps());
  }

 protected:
  void runStep(std::uint64_t k) override {
    const ::uvms::ActuatorCommand& cmd = *command_.used();
    const ::uvms::DisturbanceApplied& d = *disturbance_.used();
    latency_.add(usBetween(publish_ns_[k % kPublishRing], command_.arrival(k)));
    const plant::Vec4 tau = conversions::commandTau(cmd);
    const plant::Vec4 force = conversions::disturbanceForce(d);
    cmd_guard_.count(tau, safety_.actuator_limit);
    dist_guard_.count(force, safety_.disturbance_limit);
    step_.step(k, tau, force, false);
    stepped_ = k + 1;
    // Paced: state k + 1 no earlier than (k + 1) dt / pace after state 0. Only the publish
    // waits (in the loop thread), so the recording is the unpaced one.
    if (pace_period_ns_ > 0.0) {
      paced_at_ = t0_ + static_cast<std::int64_t>(static_cast<double>(k + 1) * pace_period_ns_);
      if (monoNs() < paced_at_) {
        paced_pending_ = true;
        wakeAt(paced_at_);
        return;
      }
    }
    publishNext();
  }

 private:
  struct HoldEpisode {
    std::uint64_t start_step = 0;
    std::uint64_t end_step = 0;
    double detection_ms = 0.0;
    double duration_ms = 0.0;
    std::int64_t start_ns = 0;
    bool ended = false;
  };

  void publishNext() {
    publishState(stepped_);
    step_time_.add(usBetween(publish_ns_[(stepped_ - 1) % kPublishRing], publish_ns_[stepped_ % kPublishRing]));
    if (stepped_ >= process().steps()) markDone();
  }

  void publishState(std::uint64_t k) {
    step_.sample(id(), k, state_sample_);
    publish_ns_[k % kPublishRing] = monoNs();
    out_.write(state_sample_);  // lockstep: a refused write goes out from the loop thread
    if (rt::progressDue(k, progress_sent_ > 0, last_progress_, progress_period_, process().steps())) {
      progress_.write(state_sample_);
      last_progress_ = k;
      ++progress_sent_;
    }
    last_step_ = k;
    telemetry_.step = k;
  }

  // Real time: every command that came since the last tick.
  void takeCommands(std::uint64_t s) {
    bool on_time = false;
    ::uvms::ActuatorCommand cmd;
    std::int64_t arrival = 0;
    while (command_events_.pop(cmd, arrival)) {
      const std::uint64_t c = cmd.step();
      if (c > s) {
        ++stale_;  // for a state not published yet: a foreign or restarted writer
        continue;
      }
      if (s - c < kPublishRing) latency_.add(usBetween(publish_ns_[c % kPublishRing], arrival));
      if (c < s) ++telemetry_.late;
      if (c == s) on_time = true;
      if (!any_cmd_ || c >= held_cmd_step_) {
        if (any_cmd_ && c == held_cmd_step_) ++duplicates_;
        // In hold, only a command for one of the newest states rejoins: a backlog from a
        // stalled controller must not drive the plant.
        if (in_hold_ && c + kRejoinSteps < s) continue;
        if (!(any_cmd_ && c == held_cmd_step_)) last_fresh_ns_ = arrival;
        tau_raw_ = conversions::commandTau(cmd);
        cmd_guard_.count(tau_raw_, safety_.actuator_limit);
        held_cmd_step_ = c;
        any_cmd_ = true;
      }
    }
    if (!on_time) ++telemetry_.missing;
  }

  // Real time: the disturbance of step s (one published ahead waits for its step).
  void takeDisturbances(std::uint64_t s) {
    ::uvms::DisturbanceApplied d;
    while (disturbance_events_.pop(d)) {
      const std::uint64_t ds = d.step();
      if (ds > s) {
        future_disturbance_.setFloor(s);
        if (!future_disturbance_.offer(d, 0)) ++too_far_;
      } else if (!any_dist_ || ds >= held_dist_step_) {
        dist_ = conversions::disturbanceForce(d);
        dist_guard_.count(dist_, safety_.disturbance_limit);
        held_dist_step_ = ds;
        any_dist_ = true;
      }
    }
    future_disturbance_.setFloor(s);
    if (const auto* f = future_disturbance_.get(s)) {
      dist_ = conversions::disturbanceForce(*f);
      dist_guard_.count(dist_, safety_.disturbance_limit);
      held_dist_step_ = s;
      any_dist_ = true;
    }
  }

  void updateFailsafe(std::int64_t now, std::uint64_t s) {
    const auto timeout_ns = static_cast<std::int64_t>(std::llround(safety_.command_timeout * 1e9));
    const bool fresh = now - last_fresh_ns_ <= timeout_ns;
    if (!in_hold_ && !fresh) {
      in_hold_ = true;
      step_.engageHold();
      if (episodes_.size() < kMaxEpisodes)
        episodes_.push_back(HoldEpisode{s, 0, static_cast<double>(now - last_fresh_ns_) * 1e-6, 0.0, now, false});
      spdlog::warn("step {}: no fresh command for {:.1f} ms (timeout {:.1f} ms): fail-safe hold", s,
                   static_cast<double>(now - last_fresh_ns_) * 1e-6, safety_.command_timeout * 1e3);
      telemetry_.state = ::uvms::SERVICE_FAULT;
    } else if (in_hold_ && fresh) {
      in_hold_ = false;
      double held_ms = 0.0;
      if (!episodes_.empty() && !episodes_.back().ended) {
        HoldEpisode& e = episodes_.back();
        e.end_step = s;
        e.ended = true;
        e.duration_ms = static_cast<double>(now - e.start_ns) * 1e-6;
        held_ms = e.duration_ms;
      }
      spdlog::warn("step {}: fresh command (step {}): controller back after {:.1f} ms of hold", s, held_cmd_step_,
                   held_ms);
      telemetry_.state = ::uvms::SERVICE_RUNNING;
    }
    if (in_hold_) ++hold_steps_;
  }

  rt::StepInput<::uvms::ActuatorCommand> command_;
  rt::StepInput<::uvms::DisturbanceApplied> disturbance_;
  rt::EventInput<::uvms::ActuatorCommand> command_events_;
  rt::EventInput<::uvms::DisturbanceApplied> disturbance_events_;
  rt::StepInput<::uvms::DisturbanceApplied> future_disturbance_;
  rt::Output<::uvms::PlantState> out_;
  rt::Output<::uvms::PlantState> progress_;  // every progress_period_ steps (progress.hpp)
  std::uint64_t progress_period_;
  std::uint64_t last_progress_ = 0;
  std::uint64_t progress_sent_ = 0;
  PlantStep step_;
  sim::SafetyConfig safety_;
  double pace_period_ns_;
  std::vector<std::int64_t> publish_ns_;  // publish time of state k, ring by step
  ::uvms::PlantState state_sample_;
  std::int64_t t0_ = 0;
  std::uint64_t stepped_ = 0;
  bool paced_pending_ = false;
  std::int64_t paced_at_ = 0;
  std::uint64_t last_step_ = 0;
  plant::Vec4 tau_raw_ = plant::Vec4::Zero();  // real time: the command in force, before saturation
  plant::Vec4 dist_ = plant::Vec4::Zero();
  std::uint64_t held_cmd_step_ = 0;
  bool any_cmd_ = false;
  std::uint64_t held_dist_step_ = 0;
  bool any_dist_ = false;
  bool in_hold_ = false;
  std::int64_t last_fresh_ns_ = 0;
  std::uint64_t hold_steps_ = 0;
  std::vector<HoldEpisode> episodes_;
  std::uint64_t stale_ = 0;
  std::uint64_t duplicates_ = 0;
  std::uint64_t too_far_ = 0;
  Guard cmd_guard_;
  Guard dist_guard_;
  rt::SampleSet latency_;    // state k published -> command k arrived [us]
  rt::SampleSet jitter_;     // real time: |period - nominal| [us]
  rt::SampleSet step_time_;  // lockstep: state k -> state k + 1 published [us]
};

PlantVehicle& plantOf(rt::Process& p, std::size_t i) { return static_cast<PlantVehicle&>(p.vehicle(i)); }

}  // namespace

runtime::ServiceInfo PlantService::info() const {
  return {"plant", "uvms-plant: the true plant of the distributed loop", runtime::Path::kCritical};
}

void PlantService::addOptions(runtime::CommandLine& cl) {
  cl.app().add_option("--min-state-readers", options_.min_state_readers_text,
                      "Readers of uvms/plant/state and uvms/plant/progress to wait for before publishing state 0 (one per reading process and topic)");
  cl.app().add_option("--settle-ms", options_.settle_text, "Extra wait after the peers matched [ms] (default 250)");
  cl.app().add_option("--ack-timeout-ms", options_.ack_timeout_text,
                      "Bounded wait for the final state's acknowledgements [ms] (default 2000)");
  cl.app().add_option("--pace", options_.pace_text, "Lockstep: at most R simulated seconds per wall second (0 = unpaced)");
  cl.check([this, &cl] {
    options_.min_state_readers =
        static_cast<int>(runtime::parseUnsigned("--min-state-readers", options_.min_state_readers_text, 0, 4096));
    options_.settle_ms = static_cast<std::int64_t>(runtime::parseUnsigned("--settle-ms", options_.settle_text, 0, 10000));
    options_.ack_timeout_ms =
        static_cast<std::int64_t>(runtime::parseUnsigned("--ack-timeout-ms", options_.ack_timeout_text, 0, 60000));
    options_.pace = runtime::parseNumber("--pace", options_.pace_text, 0.0, 1e6);
    (void)cl;
  });
}

void PlantService::configure(runtime::Process& process) {
  scenario_ = conversions::loadScenario(process.options().scenario);
  if (options_.pace > 0.0 && !process.lockstep())
    throw std::invalid_argument("--pace applies to --clock lockstep only (real time runs at --rate-hz)");
  process.setRun(static_cast<std::uint64_t>(scenario_.steps()), scenario_.dt);
  spdlog::info("scenario '{}': {} steps of {} s, clock {}{}", scenario_.name, scenario_.steps(), scenario_.dt,
               runtime::clockName(process.clock()),
               !process.lockstep() ? fmt::format(" at {} Hz", process.options().rate_hz)
               : options_.pace > 0.0 ? fmt::format(", paced at {} x real time", options_.pace)
                                     : std::string());
}

void PlantService::open(runtime::Process& process) {
  process.writer<::uvms::PlantState>(runtime::kPlantStateTopic);
  process.writer<::uvms::PlantState>(runtime::kPlantProgressTopic);
  process.port<::uvms::ActuatorCommand>(runtime::kActuatorCommandTopic);
  process.port<::uvms::DisturbanceApplied>(runtime::kDisturbanceAppliedTopic);
}

std::unique_ptr<runtime::Vehicle> PlantService::makeVehicle(runtime::Process& process, std::size_t index) {
  return std::make_unique<PlantVehicle>(process, index, scenario_, options_);
}

std::vector<std::pair<std::string, std::function<bool()>>> PlantService::readiness(runtime::Process& process) {
  auto& states = process.writer<::uvms::PlantState>(runtime::kPlantStateTopic);
  auto& progress = process.writer<::uvms::PlantState>(runtime::kPlantProgressTopic);
  auto* commands = process.portOf(runtime::kActuatorCommandTopic);
  auto* disturbances = process.portOf(runtime::kDisturbanceAppliedTopic);
  const int min = options_.min_state_readers;
  spdlog::info("waiting up to {} s for the command and disturbance writers and {} state reader(s)",
               process.options().ready_timeout_s, min);
  return {{"ActuatorCommand writer on uvms/control/command (uvms-mpc)", [commands] { return commands->matched() >= 1; }},
          {"DisturbanceApplied writer on uvms/disturbance/applied (uvms-disturbance)",
           [disturbances] { return disturbances->matched() >= 1; }},
          {std::to_string(min) + " PlantState reader(s) on uvms/plant/state and uvms/plant/progress",
           [&states, &progress, min] { return states.matched() + progress.matched() >= min; }}};
}

bool PlantService::startup(runtime::Process& process) {
  // Matching is per endpoint pair: give each peer's other endpoints a moment to match too.
  if (!process.sleepUntil(monoNs() + options_.settle_ms * 1000000)) return false;
  spdlog::info("peers matched: {} command writer(s), {} disturbance writer(s), {} state and {} progress reader(s)",
               process.portOf(runtime::kActuatorCommandTopic)->matched(),
               process.portOf(runtime::kDisturbanceAppliedTopic)->matched(),
               process.writer<::uvms::PlantState>(runtime::kPlantStateTopic).matched(),
               process.writer<::uvms::PlantState>(runtime::kPlantProgressTopic).matched());
  if (process.lockstep()) return true;
  return closeTheLoop(process);
}

// Real time: a matched writer is one side of a pair; under packet loss a peer can learn of
// the plant's endpoints seconds later than the plant learnt of its. Real time cannot replay
// what such a peer missed, so the clock starts once the loop is closed both ways: state 0
// acknowledged by every matched reader, and a command and a disturbance back for every
// vehicle (through writers that matched our readers).
bool PlantService::closeTheLoop(runtime::Process& process) {
  for (std::size_t i = 0; i < process.vehicleCount(); ++i) {
    std::lock_guard<std::mutex> lock(process.vehicle(i).mutex());
    plantOf(process, i).publishInitial();
  }
  auto& states = process.writer<::uvms::PlantState>(runtime::kPlantStateTopic);
  auto& progress = process.writer<::uvms::PlantState>(runtime::kPlantProgressTopic);
  const std::int64_t start = monoNs();
  const auto bound = static_cast<std::int64_t>(process.options().ready_timeout_s * 1e9);
  std::int64_t acked = -1, cmd = -1, dist = -1;  // when each was first met [ns after state 0]
  auto ms = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-6; };
  while (!process.stopping()) {
    using eprosima::fastrtps::types::ReturnCode_t;
    if (acked < 0 &&
        states.native()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 20000000u)) ==
            ReturnCode_t::RETCODE_OK &&
        progress.native()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 0u)) == ReturnCode_t::RETCODE_OK)
      acked = monoNs() - start;
    bool all_cmd = true, all_dist = true;
    for (std::size_t i = 0; i < process.vehicleCount(); ++i) {
      std::lock_guard<std::mutex> lock(process.vehicle(i).mutex());
      all_cmd = all_cmd && plantOf(process, i).heardCommand();
      all_dist = all_dist && plantOf(process, i).heardDisturbance();
    }
    if (cmd < 0 && all_cmd) cmd = monoNs() - start;
    if (dist < 0 && all_dist) dist = monoNs() - start;
    const bool closed = acked >= 0 && cmd >= 0 && dist >= 0;
    if (closed)
      spdlog::info("loop closed after state 0: acknowledged by all {} state readers at {:.1f} ms, first command at "
                   "{:.1f} ms, first disturbance at {:.1f} ms; the clock starts",
                   states.matched() + progress.matched(), ms(acked), ms(cmd), ms(dist));
    else if (monoNs() - start > bound)
      spdlog::warn("loop not closed {} s after state 0 ({}{}{}): the clock starts anyway, the fail-safe hold drives "
                   "until commands come",
                   process.options().ready_timeout_s, acked >= 0 ? "" : "state 0 unacknowledged; ",
                   cmd >= 0 ? "" : "no command; ", dist >= 0 ? "" : "no disturbance");
    if (closed || monoNs() - start > bound) {
      const std::int64_t t0 = monoNs();
      for (std::size_t i = 0; i < process.vehicleCount(); ++i) {
        std::lock_guard<std::mutex> lock(process.vehicle(i).mutex());
        plantOf(process, i).clockStarted(t0);
      }
      // A tick later than the command timeout is a pause (SIGSTOP, a frozen host), not
      // jitter: the steps missed are skipped and counted, never integrated in a burst.
      process.startTicker(t0, static_cast<std::int64_t>(std::llround(1e9 / process.options().rate_hz)),
                          static_cast<std::int64_t>(std::llround(scenario_.safety.command_timeout * 1e9)));
      return true;
    }
    if (acked >= 0 && !process.sleepUntil(monoNs() + 5000000)) return false;
  }
  return false;
}

void PlantService::shutdown(runtime::Process& process) {
  // The last state must reach the others before the writer goes away (they end on it). In
  // slices, so a stop request (the launcher's SIGTERM) ends the wait at once: a reader that
  // died stays matched until its lease ends and would hold the plant for the whole timeout.
  auto* writer = process.writer<::uvms::PlantState>(runtime::kPlantStateTopic).native();
  auto* progress = process.writer<::uvms::PlantState>(runtime::kPlantProgressTopic).native();
  const std::int64_t deadline = monoNs() + options_.ack_timeout_ms * 1000000;
  using eprosima::fastrtps::types::ReturnCode_t;
  while (!process.stopping()) {
    if (writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 50000000u)) == ReturnCode_t::RETCODE_OK &&
        progress->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 50000000u)) == ReturnCode_t::RETCODE_OK)
      return;
    if (monoNs() >= deadline) {
      spdlog::warn("final state not acknowledged by every reader within {} ms: leaving anyway",
                   options_.ack_timeout_ms);
      return;
    }
  }
}

}  // namespace uvms::plant_service
