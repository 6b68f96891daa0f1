#include "plant_service.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <spdlog/spdlog.h>

#include <uvms/dds/conversions.hpp>

namespace uvms::services {

namespace {
constexpr std::size_t kFifo = dds::kLockstepFifo;  // per reader: DDS history never fills
constexpr std::size_t kFutureSteps = 256;    // steps a peer may publish ahead of the plant
constexpr std::size_t kPublishRing = 4096;   // publish times kept for latency matching
constexpr auto kWait = std::chrono::milliseconds(100);
constexpr std::size_t kMaxEpisodes = 256;    // hold episodes kept for the stats file
constexpr std::uint64_t kRejoinSteps = 2;    // a command this many steps old still rejoins

double us(std::int64_t ns) { return static_cast<double>(ns) * 1e-3; }
}  // namespace

PlantService::PlantService(const Options& options, const PlantServiceOptions& plant_options,
                           const sim::Scenario& scenario, dds::Participant& participant,
                           dds::Waker& waker)
    : options_(options),
      plant_options_(plant_options),
      scenario_(scenario),
      waker_(waker),
      plant_(scenario.plant, scenario.plant_options),
      x_(scenario.initial),
      n_steps_(static_cast<std::uint64_t>(scenario.steps())),
      state_writer_(participant, dds::kPlantStateTopic),
      cmd_reader_(participant, dds::kActuatorCommandTopic, kFifo, &waker),
      dist_reader_(participant, dds::kDisturbanceAppliedTopic, dds::ReaderOptions{kFifo, &waker}),
      telemetry_(participant, "plant", options.vehicle_id),
      future_cmd_(kFutureSteps),
      future_dist_(kFutureSteps),
      publish_ns_(kPublishRing, 0),
      hold_(scenario.controller.nominal, scenario.safety) {
  episodes_.reserve(kMaxEpisodes);
}

int PlantService::run() {
  spdlog::info("scenario '{}': {} steps of {} s, clock {}{}", scenario_.name, n_steps_,
               scenario_.dt, clockName(options_.clock_mode),
               options_.clock_mode == ClockMode::kRealtime
                   ? " at " + std::to_string(options_.rate_hz) + " Hz"
                   : plant_options_.pace > 0.0
                         ? fmt::format(", paced at {} x real time", plant_options_.pace)
                         : std::string());
  telemetry_.poll(monoNs(), 0, counters_, nullptr, nullptr);
  if (!waitForPeers()) {
    if (waker_.stop_requested()) {
      writeStats(false);
      return kExitOk;
    }
    return kExitRuntime;
  }
  telemetry_.setState(::uvms::SERVICE_RUNNING);
  const int code = options_.clock_mode == ClockMode::kRealtime ? runRealtime() : runLockstep();
  loop_end_unix_s_ = unixSeconds();
  const bool completed = last_step_ == n_steps_;
  // The last state must reach the others before the writer goes away (they exit on it).
  state_writer_.native()->wait_for_acknowledgments(
      eprosima::fastrtps::Duration_t(plant_options_.ack_timeout_ms / 1000,
                                     static_cast<std::uint32_t>(plant_options_.ack_timeout_ms %
                                                                1000) * 1000000u));
  telemetry_.finish(last_step_, counters_, options_.clock_mode == ClockMode::kRealtime ? &jitter_ : nullptr,
                    &latency_);
  writeStats(completed);
  if (completed)
    spdlog::info("published PlantState({}): end of scenario", last_step_);
  else
    spdlog::info("stopped after PlantState({}) of {}", last_step_, n_steps_);
  return code;
}

bool PlantService::waitForPeers() {
  const int min_readers = plant_options_.min_state_readers;
  const std::vector<std::pair<std::string, std::function<bool()>>> conditions = {
      {"ActuatorCommand writer on uvms/control/command (uvms-mpc)",
       [&] { return cmd_reader_.matched() >= 1; }},
      {"DisturbanceApplied writer on uvms/disturbance/applied (uvms-disturbance)",
       [&] { return dist_reader_.matched() >= 1; }},
      {std::to_string(min_readers) + " PlantState reader(s) on uvms/plant/state",
       [&] { return state_writer_.matched() >= min_readers; }},
  };
  spdlog::info("waiting up to {} s for the command and disturbance writers",
               options_.ready_timeout_s);
  const std::vector<std::string> missing =
      waitReady(conditions, options_.ready_timeout_s, waker_);
  if (waker_.stop_requested()) return false;
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : "; ") + m;
    spdlog::error("peers missing after {} s: {}", options_.ready_timeout_s, list);
    return false;
  }
  // Matching is per endpoint pair: give each peer's other endpoints a moment to match too.
  if (!sleepUntil(monoNs() + static_cast<std::int64_t>(plant_options_.settle_ms) * 1000000,
                  waker_))
    return false;
  spdlog::info("peers matched: {} command writer(s), {} disturbance writer(s), {} state reader(s)",
               cmd_reader_.matched(), dist_reader_.matched(), state_writer_.matched());
  return true;
}

void PlantService::publishState(std::uint64_t step) {
  dds::to_idl(x_, dds::Stamp{options_.vehicle_id, step, static_cast<double>(step) * scenario_.dt},
              state_msg_);
  dds::to_idl(actuation_, state_msg_);
  const std::int64_t now = monoNs();
  publish_ns_[step % kPublishRing] = now;
  // A reliable KEEP_ALL writer refuses after 100 ms when a reader is 64 samples behind;
  // in lockstep that cannot be skipped, so retry until it goes or a stop is requested.
  // Realtime: the tick must not wait; a refused state is counted (state_write_failures).
  if (options_.clock_mode == ClockMode::kRealtime) {
    state_writer_.write(state_msg_);
    last_step_ = step;
    return;
  }
  bool warned = false;
  while (!state_writer_.write(state_msg_) && !waker_.stop_requested()) {
    if (!warned) spdlog::warn("PlantState({}) refused by DDS (a reader is behind); retrying", step);
    warned = true;
  }
  last_step_ = step;
}

bool PlantService::admit(const ::uvms::ActuatorCommand& cmd, plant::Vec4& tau) {
  if (cmd.vehicle_id() != options_.vehicle_id) {
    ++foreign_;
    return false;
  }
  const InputVerdict v = guardInput(dds::command_tau(cmd), scenario_.safety.actuator_limit, tau);
  cmd_guard_.count(v);
  return v != InputVerdict::kRejected;
}

bool PlantService::admit(const ::uvms::DisturbanceApplied& d, plant::Vec4& force) {
  if (d.vehicle_id() != options_.vehicle_id) {
    ++foreign_;
    return false;
  }
  const InputVerdict v =
      guardInput(dds::disturbance_force(d), scenario_.safety.disturbance_limit, force);
  dist_guard_.count(v);
  return v != InputVerdict::kRejected;
}

void PlantService::drainLockstep(std::uint64_t k) {
  std::int64_t arrival = 0;
  ::uvms::ActuatorCommand cmd;
  while (cmd_reader_.pop(cmd, arrival)) {
    plant::Vec4 checked;
    if (!admit(cmd, checked)) continue;  // never integrated, never blocks a step
    const std::uint64_t s = cmd.step();
    if (s < k) {
      ++stale_;
      continue;
    }
    if (s == k) {
      if (have_cmd_) {
        ++duplicates_;
        continue;
      }
      latency_.add(us(arrival - publish_ns_[k % kPublishRing]));
      cmd_msg_ = cmd;
      have_cmd_ = true;
      continue;
    }
    if (future_cmd_.has(s)) ++duplicates_;
    if (!future_cmd_.put(k, s, cmd)) {
      ++too_far_;
      spdlog::warn("ActuatorCommand({}) is more than {} steps ahead of step {}; dropped", s,
                   kFutureSteps, k);
    }
  }
  ::uvms::DisturbanceApplied d;
  while (dist_reader_.pop(d)) {
    plant::Vec4 checked;
    if (!admit(d, checked)) continue;
    const std::uint64_t s = d.step();
    if (s < k) {
      ++stale_;
      continue;
    }
    if (s == k) {
      if (have_dist_) {
        ++duplicates_;
        continue;
      }
      dist_msg_ = d;
      have_dist_ = true;
      continue;
    }
    if (future_dist_.has(s)) ++duplicates_;
    if (!future_dist_.put(k, s, d)) {
      ++too_far_;
      spdlog::warn("DisturbanceApplied({}) is more than {} steps ahead of step {}; dropped", s,
                   kFutureSteps, k);
    }
  }
}

int PlantService::runLockstep() {
  const double dt = scenario_.dt;
  publishState(0);
  loop_start_unix_s_ = unixSeconds();
  const std::int64_t t0 = publish_ns_[0];
  const double pace_period_ns = plant_options_.pace > 0.0 ? dt * 1e9 / plant_options_.pace : 0.0;
  for (std::uint64_t k = 0; k < n_steps_; ++k) {
    have_cmd_ = future_cmd_.take(k, cmd_msg_);
    have_dist_ = future_dist_.take(k, dist_msg_);
    std::uint64_t waits_here = 0;
    while (!(have_cmd_ && have_dist_)) {
      drainLockstep(k);
      if (have_cmd_ && have_dist_) break;
      if (waker_.stop_requested()) return kExitOk;
      if (!waker_.wait_for(kWait, [&] {
            return cmd_reader_.queued() > 0 || dist_reader_.queued() > 0;
          })) {
        ++waits_;
        if (++waits_here % 50 == 0)
          spdlog::warn("step {}: still waiting for{}{} after {} s", k,
                       have_cmd_ ? "" : " ActuatorCommand", have_dist_ ? "" : " DisturbanceApplied",
                       static_cast<double>(waits_here) * 0.1);
      }
      telemetry_.poll(monoNs(), k, counters_, nullptr, &latency_);
    }
    // Saturated to the limits (finite: rejected samples never got here).
    tau_raw_ = dds::command_tau(cmd_msg_);
    (void)guardInput(tau_raw_, scenario_.safety.actuator_limit, tau_);
    (void)guardInput(dds::disturbance_force(dist_msg_), scenario_.safety.disturbance_limit, dist_);
    if (!tau_.allFinite() || !dist_.allFinite()) {
      spdlog::error("step {}: non-finite {}; stopping", k,
                    tau_.allFinite() ? "disturbance" : "command");
      return kExitRuntime;
    }
    plant_.step(x_, static_cast<double>(k) * dt, dt, tau_, dist_);
    actuation_ = control::Actuation{tau_, tau_raw_ - tau_, false};
    // Paced: state k + 1 no earlier than (k + 1) dt / pace after state 0. Only the publish
    // waits, so the recording is the unpaced one.
    if (pace_period_ns > 0.0 &&
        !sleepUntil(t0 + static_cast<std::int64_t>(static_cast<double>(k + 1) * pace_period_ns),
                    waker_))
      return kExitOk;
    publishState(k + 1);
    counters_.steps = k + 1;
    step_time_.add(us(publish_ns_[(k + 1) % kPublishRing] - publish_ns_[k % kPublishRing]));
    telemetry_.poll(monoNs(), k + 1, counters_, nullptr, &latency_);
  }
  return kExitOk;
}

bool PlantService::waitForLoopClosed() {
  // A matched writer is one side of a pair: under packet loss a peer can learn of the plant's
  // endpoints seconds later than the plant learnt of its (SEDP repairs run once a second).
  // Realtime cannot replay what such a peer missed, so the clock starts once the loop is
  // closed both ways: an acknowledgement of state 0 comes only from a reader that matched
  // this writer, and a command (disturbance) only through a writer that matched our reader.
  const std::int64_t start = monoNs();
  const auto bound = static_cast<std::int64_t>(options_.ready_timeout_s * 1e9);
  // When each condition was first met [ns after state 0]; -1 = not yet.
  std::int64_t acked = -1, cmd = -1, dist = -1;
  auto ms = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-6; };
  while (!waker_.stop_requested()) {
    if (acked < 0 && state_writer_.native()->wait_for_acknowledgments(
                         eprosima::fastrtps::Duration_t(0, 20000000u)) ==
                         eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      acked = monoNs() - start;
    // Nothing pops here, so the readers' missed-notification poll is asked for directly.
    cmd_reader_.pollMissed();
    dist_reader_.pollMissed();
    if (cmd < 0 && cmd_reader_.queued() > 0) cmd = monoNs() - start;
    if (dist < 0 && dist_reader_.queued() > 0) dist = monoNs() - start;
    if (acked >= 0 && cmd >= 0 && dist >= 0) {
      spdlog::info("loop closed after state 0: acknowledged by all {} state readers at {:.1f} "
                   "ms, first command at {:.1f} ms, first disturbance at {:.1f} ms; the clock "
                   "starts",
                   state_writer_.matched(), ms(acked), ms(cmd), ms(dist));
      return true;
    }
    if (monoNs() - start > bound) {
      spdlog::warn("loop not closed {} s after state 0 ({}{}{}): the clock starts anyway, the "
                   "fail-safe hold drives until commands come",
                   options_.ready_timeout_s, acked >= 0 ? "" : "state 0 unacknowledged; ",
                   cmd >= 0 ? "" : "no command; ", dist >= 0 ? "" : "no disturbance");
      return true;
    }
    if (acked >= 0)
      waker_.wait_for(kWait, [&] { return cmd_reader_.queued() > 0 && dist_reader_.queued() > 0; });
  }
  return false;
}

int PlantService::runRealtime() {
  const double dt = scenario_.dt;
  const auto period = static_cast<std::int64_t>(std::llround(1e9 / options_.rate_hz));
  publishState(0);
  if (!waitForLoopClosed()) return kExitOk;
  loop_start_unix_s_ = unixSeconds();
  const std::int64_t t0 = monoNs();
  std::int64_t previous_wake = t0;
  last_fresh_ns_ = t0;  // no command within the timeout of the clock's start holds too
  std::int64_t arrival = 0;
  ::uvms::ActuatorCommand cmd;
  ::uvms::DisturbanceApplied d;
  for (std::uint64_t k = 1; k <= n_steps_; ++k) {
    const std::int64_t tick = t0 + static_cast<std::int64_t>(k) * period;
    if (!sleepUntil(tick, waker_)) break;
    const std::int64_t now = monoNs();
    jitter_.add(us(std::llabs((now - previous_wake) - period)));
    previous_wake = now;
    if (now - tick > period) ++counters_.deadline_misses;  // woke a whole period late

    const std::uint64_t s = k - 1;  // the step integrated now, from state s to state k
    bool on_time = false;
    while (cmd_reader_.pop(cmd, arrival)) {
      plant::Vec4 checked;
      if (!admit(cmd, checked)) continue;
      const std::uint64_t c = cmd.step();
      if (c > s) {
        ++stale_;  // for a state not published yet: a foreign or restarted writer
        continue;
      }
      if (s - c < kPublishRing) latency_.add(us(arrival - publish_ns_[c % kPublishRing]));
      if (c < s) ++counters_.late;
      if (c == s) on_time = true;
      if (!any_cmd_ || c >= held_cmd_step_) {
        if (any_cmd_ && c == held_cmd_step_) ++duplicates_;
        // In hold, only a command for one of the newest states rejoins: a backlog from a
        // stalled controller must not drive the plant.
        if (in_hold_ && c + kRejoinSteps < s) continue;
        if (!(any_cmd_ && c == held_cmd_step_)) last_fresh_ns_ = arrival;
        tau_ = checked;
        tau_raw_ = dds::command_tau(cmd);
        held_cmd_step_ = c;
        any_cmd_ = true;
      }
    }
    if (!on_time) ++counters_.missing;
    while (dist_reader_.pop(d)) {
      plant::Vec4 checked;
      if (!admit(d, checked)) continue;
      const std::uint64_t ds = d.step();
      if (ds > s) {
        if (!future_dist_.put(s, ds, d)) ++too_far_;
      } else if (!any_dist_ || ds >= held_dist_step_) {
        dist_ = checked;
        held_dist_step_ = ds;
        any_dist_ = true;
      }
    }
    if (future_dist_.take(s, d)) {
      (void)guardInput(dds::disturbance_force(d), scenario_.safety.disturbance_limit, dist_);
      held_dist_step_ = s;
      any_dist_ = true;
    }
    if (!tau_.allFinite() || !dist_.allFinite()) {
      spdlog::error("step {}: non-finite {}; stopping", s,
                    tau_.allFinite() ? "disturbance" : "command");
      return kExitRuntime;
    }
    updateFailsafe(now, s);
    const plant::Vec4 applied = in_hold_ ? hold_.command(x_) : tau_;
    plant_.step(x_, static_cast<double>(s) * dt, dt, applied, dist_);
    actuation_ = control::Actuation{applied,
                                    in_hold_ ? plant::Vec4::Zero().eval() : (tau_raw_ - tau_).eval(),
                                    in_hold_};
    publishState(k);
    counters_.steps = k;
    telemetry_.poll(now, k, counters_, &jitter_, &latency_);
  }
  return kExitOk;
}

void PlantService::updateFailsafe(std::int64_t now, std::uint64_t s) {
  const auto timeout_ns =
      static_cast<std::int64_t>(std::llround(scenario_.safety.command_timeout * 1e9));
  const bool fresh = now - last_fresh_ns_ <= timeout_ns;
  if (!in_hold_ && !fresh) {
    in_hold_ = true;
    hold_.engage(x_.q);
    if (episodes_.size() < kMaxEpisodes)
      episodes_.push_back(HoldEpisode{s, 0, static_cast<double>(now - last_fresh_ns_) * 1e-6, 0.0,
                                      now, false});
    spdlog::warn("step {}: no fresh command for {:.1f} ms (timeout {:.1f} ms): fail-safe hold", s,
                 static_cast<double>(now - last_fresh_ns_) * 1e-6,
                 scenario_.safety.command_timeout * 1e3);
    telemetry_.setState(::uvms::SERVICE_FAULT);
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
    spdlog::warn("step {}: fresh command (step {}): controller back after {:.1f} ms of hold", s,
                 held_cmd_step_, held_ms);
    telemetry_.setState(::uvms::SERVICE_RUNNING);
  }
  if (in_hold_) ++hold_steps_;
}

void PlantService::writeStats(bool completed) {
  const bool realtime = options_.clock_mode == ClockMode::kRealtime;
  nlohmann::json j;
  j["steps"] = counters_.steps;
  j["n_steps"] = n_steps_;
  j["completed"] = completed;
  j["last_state_step"] = last_step_;
  j["waits"] = waits_;
  j["late"] = counters_.late;
  j["missing"] = counters_.missing;
  j["stale"] = stale_;
  j["duplicates"] = duplicates_;
  j["dropped_too_far_ahead"] = too_far_;
  j["deadline_misses"] = counters_.deadline_misses;
  j["foreign_vehicle"] = foreign_;
  auto guard = [](const GuardCounters& g) {
    return nlohmann::json{{"accepted", g.accepted}, {"saturated", g.saturated},
                          {"rejected_non_finite", g.rejected}};
  };
  j["commands"] = guard(cmd_guard_);
  j["disturbances"] = guard(dist_guard_);
  nlohmann::json episodes = nlohmann::json::array();
  const std::int64_t end_ns = monoNs();
  for (const HoldEpisode& e : episodes_)
    episodes.push_back({{"start_step", e.start_step},
                        {"end_step", e.ended ? nlohmann::json(e.end_step) : nlohmann::json(nullptr)},
                        {"detection_ms", e.detection_ms},
                        {"duration_ms", e.ended ? e.duration_ms
                                                : static_cast<double>(end_ns - e.start_ns) * 1e-6}});
  j["failsafe"] = {{"command_timeout_s", scenario_.safety.command_timeout},
                   {"hold_episodes", episodes_.size()},
                   {"hold_steps", hold_steps_},
                   {"in_hold_at_end", in_hold_},
                   {"episodes", episodes}};
  j["commands_received"] = cmd_reader_.received();
  j["disturbances_received"] = dist_reader_.counters().received;
  j["state_write_failures"] = state_writer_.failures();
  j["latency_state_to_command"] = toJson(latency_.run());
  j["period_jitter"] = realtime ? toJson(jitter_.run()) : nlohmann::json(nullptr);
  j["step_time"] = realtime ? nlohmann::json(nullptr) : toJson(step_time_.run());
  // Wall clock (Unix s) of state 0 and of the loop's end: lets a fleet's runs be overlaid.
  j["loop_start_unix_s"] = loop_start_unix_s_;
  j["loop_end_unix_s"] = loop_end_unix_s_;
  if (realtime) j["rate_hz"] = options_.rate_hz;
  if (!realtime) j["pace"] = plant_options_.pace;
  j["final_state"] = {{"q", {x_.q[0], x_.q[1], x_.q[2], x_.q[3]}},
                      {"qd", {x_.qd[0], x_.qd[1], x_.qd[2], x_.qd[3]}}};
  writeStatsFile(options_, "plant", std::move(j));
}

}  // namespace uvms::services
