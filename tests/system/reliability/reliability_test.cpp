// Reliability of the distributed loop as real processes (docs/reliability.md):
//  - realtime: kill -9 of uvms-mpc -> the plant's own hold law within the command timeout,
//    the restarted controller rejoins; figures (detection, time in hold, largest tracking
//    error during the outage) printed as REPORT lines; no NaN/inf in any observed signal.
//  - realtime: kill -9 of uvms-supervisor after a runtime mode request -> the restarted
//    supervisor (same --out and --run-id) publishes the requested mode again.
//  - lockstep: a hostile peer floods every input topic with garbage (non-finite, other
//    vehicles, stale and duplicate steps, invalid requests): every sample is filtered and
//    counted and the final state is bit-identical to the clean run.
//  - lockstep: the compensator stopped (SIGSTOP) in MPC mode holds the loop within half its
//    state window; the switch to RMPF after it resumes runs, bit-identical to a clean run.
// Timing is asserted with wide margins only.
#include <algorithm>
#include <array>
#include <csignal>
#include <cstdio>
#include <iterator>
#include <limits>

#include <gtest/gtest.h>

#include "harness.hpp"
#include <uvms/testing/domains.hpp>

namespace uvms::reliability_test {
namespace {

// Real-time writers are KEEP_LAST (uvms.realtime): KEEP_ALL ones would block 100 ms per tick
// on the dead MPC's reader until its lease ended.
TEST(Reliability, RealtimeControllerKillHoldsThenRejoins) {
  const double dt = 0.004;  // 250 Hz
  LoopRun run = makeRun("controller_kill", uvms::testing::domain(), "realtime", 6.0, dt);  // 1500 steps
  run.qos = shortLeaseQos(run.dir);
  ASSERT_FALSE(run.qos.empty());
  Observer observer(run.domain, kVehicle, run.qos);
  std::map<std::string, std::unique_ptr<Child>> kids;
  for (const char* s : {"reference", "disturbance", "supervisor", "fuzzy", "mpc"})
    kids[s] = run.start(s);
  kids["plant"] = run.start("plant");

  ASSERT_TRUE(waitStep(observer, 250, 40s)) << "loop did not reach step 250 (see " << run.dir << ")";
  const std::uint64_t kill_step = observer.newestStep();
  const std::int64_t kill_ns = nowNs();
  Observer::ServiceHealth mpc_health;
  ASSERT_TRUE(observer.serviceHealth("mpc", mpc_health)) << "no HealthStatus from the supervisor";
  EXPECT_TRUE(mpc_health.alive && mpc_health.progressing) << mpc_health.detail;
  kids["mpc"]->crash();
  // The supervisor's health view: mpc no longer progressing (or its writer not alive).
  double health_detect_ms = -1.0;
  const auto health_deadline = Clock::now() + 5s;
  while (Clock::now() < health_deadline) {
    if (observer.serviceHealth("mpc", mpc_health) &&
        !(mpc_health.alive && mpc_health.progressing)) {
      health_detect_ms = static_cast<double>(nowNs() - kill_ns) * 1e-6;
      break;
    }
    std::this_thread::sleep_for(10ms);
  }
  const std::string health_detail = mpc_health.detail;
  ASSERT_TRUE(waitStep(observer, kill_step + 200, 20s));
  const std::uint64_t restart_step = observer.newestStep();
  kids["mpc"] = run.start("mpc");  // same arguments: it rejoins the running loop

  EXPECT_EQ(kids["plant"]->waitExit(40s), 0);
  for (const char* s : {"reference", "disturbance", "supervisor", "fuzzy", "mpc"})
    EXPECT_EQ(kids[s]->waitExit(10s), 0) << s;
  expectFreshParticipantId(run.dir + "/mpc.log");

  const nlohmann::json plant = run.stats("plant");
  ASSERT_TRUE(plant.is_object()) << "no plant.stats.json";
  const auto& fs_json = plant.at("failsafe");
  const auto& episodes = fs_json.at("episodes");
  const nlohmann::json* outage = nullptr;
  int before_kill = 0;
  for (const auto& e : episodes) {
    // A hold that ended before the kill is spurious (commands more than 20 ms late on a
    // loaded machine); one still on at the kill is the outage, the kill fell into it.
    if (!e.at("end_step").is_null() && e.at("end_step").get<std::uint64_t>() + 1 < kill_step) {
      ++before_kill;
      continue;
    }
    if (outage == nullptr) outage = &e;
  }
  ASSERT_NE(outage, nullptr) << "no hold after the controller was killed: " << fs_json.dump();
  const std::uint64_t hold_start = (*outage).at("start_step").get<std::uint64_t>();
  ASSERT_FALSE((*outage).at("end_step").is_null()) << "the restarted controller never rejoined";
  const std::uint64_t hold_end = (*outage).at("end_step").get<std::uint64_t>();
  EXPECT_GT(hold_end, restart_step) << "hold released before the controller came back";

  // Detection: kill -> the first state the hold law produced reached the observer.
  const auto states = observer.states();
  double detection_ms = hold_start + 1 < kill_step ? 0.0 : -1.0;  // already holding at the kill
  double err_max[4] = {0, 0, 0, 0};
  for (const auto& row : states) {
    if (row.step == hold_start + 1 && detection_ms < 0.0)
      detection_ms = static_cast<double>(row.arrival_ns - kill_ns) * 1e-6;
    if (row.step > hold_start && row.step <= hold_end) {
      std::array<double, 4> ref{};
      if (!observer.reference(row.step, ref)) continue;
      for (int i = 0; i < 4; ++i) err_max[i] = std::max(err_max[i], std::abs(row.q[i] - ref[i]));
    }
  }
  const double timeout_ms = 20.0;
  std::printf("REPORT controller_kill: rate 250 Hz, command timeout %.0f ms; killed at step %llu\n",
              timeout_ms, static_cast<unsigned long long>(kill_step));
  std::printf("REPORT detection: kill -> first held state observed %.1f ms; plant-measured "
              "(last fresh command -> hold) %.1f ms; hold from step %llu\n",
              detection_ms, (*outage).at("detection_ms").get<double>(),
              static_cast<unsigned long long>(hold_start));
  std::printf("REPORT time in hold: %.0f ms (%llu steps; controller restarted at step %llu, "
              "rejoined at step %llu)\n",
              (*outage).at("duration_ms").get<double>(),
              static_cast<unsigned long long>(hold_end - hold_start),
              static_cast<unsigned long long>(restart_step),
              static_cast<unsigned long long>(hold_end));
  std::printf("REPORT largest tracking error during the outage: X %.3f m, Z %.3f m, pitch %.3f "
              "rad, link %.3f rad\n",
              err_max[0], err_max[1], err_max[2], err_max[3]);
  std::printf("REPORT health: supervisor reported mpc unhealthy %.0f ms after the kill (%s)\n",
              health_detect_ms, health_detail.c_str());
  std::printf("REPORT spurious hold episodes before the kill: %d; hold steps in total %llu\n",
              before_kill, static_cast<unsigned long long>(fs_json.at("hold_steps").get<std::uint64_t>()));
  ASSERT_GE(detection_ms, 0.0) << "the first held state was not observed";
  // Bound: timeout + one period; the margin is for a loaded 2-core machine.
  EXPECT_LT(detection_ms, timeout_ms + 4.0 + 250.0);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(std::isfinite(err_max[i])) << kAxes[i];
  EXPECT_GE(health_detect_ms, 0.0) << "the health topic never showed the controller's loss";
  EXPECT_LT(health_detect_ms, 4000.0);
  EXPECT_EQ(observer.nonFinite(), 0u) << "NaN or infinity in an observed signal";
  EXPECT_TRUE(plant.at("completed").get<bool>());
  for (const auto& v : plant.at("final_state").at("q")) EXPECT_TRUE(std::isfinite(v.get<double>()));
  const nlohmann::json mpc = run.stats("mpc");  // the restarted instance
  ASSERT_TRUE(mpc.is_object());
  EXPECT_TRUE(mpc.at("completed").get<bool>());
  EXPECT_GT(mpc.at("steps").get<std::uint64_t>(), 0u);
}

// A KEEP_ALL state writer whose history is full of samples the dead supervisor never
// acknowledged would block the plant 100 ms per tick and starve the restarted one, hence
// KEEP_LAST real-time writers (docs/qos.md). Runs over UDP and over SHM + UDP as shm.*
// (shortLeaseQos): over SHM a restarted process must not take its dead predecessor's
// participant id and ports, or it is not heard for seconds.
TEST(Reliability, RealtimeSupervisorRestartRecoversMode) {
  // 12 s: a restarted participant can need 1-4 s before the others hear it over SHM, and
  // in 6 s the run could end before the observer matched the new status writer.
  LoopRun run = makeRun("supervisor_restart", uvms::testing::domain(), "realtime", 12.0, 0.004);
  run.qos = shortLeaseQos(run.dir);
  ASSERT_FALSE(run.qos.empty());
  Observer observer(run.domain, kVehicle, run.qos);
  runtime::Writer<::uvms::ModeRequest> requests(observer.participant(), runtime::kModeRequestTopic);
  std::map<std::string, std::unique_ptr<Child>> kids;
  for (const char* s : {"reference", "disturbance", "supervisor", "fuzzy", "mpc"})
    kids[s] = run.start(s);
  kids["plant"] = run.start("plant");
  ASSERT_TRUE(waitStep(observer, 150, 40s));
  ASSERT_TRUE(requests.waitForMatched(1, 5000ms));
  ::uvms::ModeRequest req;
  req.vehicle_id(kVehicle);
  req.request_id(7);
  req.requester("reliability_test");
  req.mode(::uvms::MODE_MPC);
  req.at_time(-1.0);
  ASSERT_TRUE(requests.write(req));
  ::uvms::SupervisorStatus st;
  const auto deadline = Clock::now() + 10s;
  while (Clock::now() < deadline && !(observer.latestStatus(st) && st.mode() == ::uvms::MODE_MPC))
    std::this_thread::sleep_for(5ms);
  ASSERT_EQ(st.mode(), ::uvms::MODE_MPC) << "the request was not applied";
  const std::uint32_t count_before = st.switch_count();
  const std::uint64_t switch_step = st.switch_step();

  kids["supervisor"]->crash();
  const std::uint64_t crash_step = observer.newestStep();
  const std::uint64_t statuses_at_crash = observer.statuses();
  std::this_thread::sleep_for(300ms);
  const std::int64_t restart_ns = nowNs();
  kids["supervisor"] = run.start("supervisor");
  // A status from the new instance: published after the crash step.
  const auto deadline2 = Clock::now() + 15s;
  bool fresh = false;
  while (Clock::now() < deadline2 && !fresh) {
    fresh = observer.statuses() > statuses_at_crash && observer.latestStatus(st) &&
            st.step() > crash_step;
    if (!fresh) std::this_thread::sleep_for(5ms);
  }
  const double recover_ms = static_cast<double>(nowNs() - restart_ns) * 1e-6;
  ASSERT_TRUE(fresh) << "no status from the restarted supervisor";
  expectFreshParticipantId(run.dir + "/supervisor.log");
  std::printf("REPORT supervisor_restart: killed at step %llu, first status of the new instance "
              "%.0f ms after its start, mode %s, switches %u (before the crash %u)\n",
              static_cast<unsigned long long>(crash_step), recover_ms,
              conversions::toString(st.mode()), st.switch_count(), count_before);
  EXPECT_EQ(st.mode(), ::uvms::MODE_MPC) << "restarted supervisor lost the requested mode";
  EXPECT_EQ(st.switch_count(), count_before);
  EXPECT_EQ(st.switch_step(), switch_step);
#ifdef UVMS_CTL
  if (!fs::exists(UVMS_CTL)) {
    std::printf("REPORT uvmsctl not built: late-tool status not checked\n");
  } else {  // A tool started now sees the current status and the health of every service.
    const std::string out = run.dir + "/uvmsctl_status.json";
    Child ctl(UVMS_CTL,
              std::vector<std::string>{"--qos", run.qos, "--domain", std::to_string(run.domain), "status", "--json",
                                       "--timeout", "5"},
              out);
    EXPECT_EQ(ctl.waitExit(15s), 0);
    std::ifstream in(out);
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty() && line[0] == '{') last = line;
    const nlohmann::json j = nlohmann::json::parse(last, nullptr, false);
    ASSERT_TRUE(j.is_object()) << "uvmsctl status printed no JSON (see " << out << ")";
    std::printf("REPORT uvmsctl status (late tool): %s\n", j.dump().c_str());
    EXPECT_EQ(j.value("mode", ""), "mpc");
    ASSERT_TRUE(j.contains("health") && j.at("health").is_object());
    EXPECT_EQ(j.at("health").at("services").size(), 6u);  // five services and the supervisor (no recorder here)
  }
#endif

  EXPECT_EQ(kids["plant"]->waitExit(40s), 0);
  // 20 s: under load a restarted supervisor has taken over 10 s to exit after "final state
  // seen: done".
  for (const char* s : {"reference", "disturbance", "supervisor", "fuzzy", "mpc"})
    EXPECT_EQ(kids[s]->waitExit(20s), 0) << s;
  EXPECT_EQ(observer.nonFinite(), 0u);
  const nlohmann::json plant = run.stats("plant");
  ASSERT_TRUE(plant.is_object());
  std::printf("REPORT supervisor outage: plant hold episodes %zu (the controller kept its last "
              "status)\n", plant.at("failsafe").at("episodes").size());
}

/// One lockstep run, optionally with the hostile peer on the same domain. Returns the
/// plant stats.
nlohmann::json lockstepRun(const std::string& name, std::uint32_t domain, bool hostile,
                           nlohmann::json* peer_report) {
  LoopRun run = makeRun(name, domain, "lockstep", 0.6, 0.002);
  std::unique_ptr<Child> peer;
  if (hostile)
    peer = std::make_unique<Child>(
        UVMS_PEER_EXE,
        std::vector<std::string>{"flood", "--domain", std::to_string(domain), "--vehicle-id", "0",
                                 "--steps", "300", "--report", run.dir + "/flood.json"},
        run.dir + "/flood.log");
  Observer observer(domain, kVehicle);
  std::map<std::string, std::unique_ptr<Child>> kids;
  for (const char* s : {"reference", "disturbance", "supervisor", "fuzzy", "mpc"})
    kids[s] = run.start(s);
  std::vector<std::string> pargs = run.args("plant");
  if (hostile) pargs.back() = "7";  // the peer reads PlantState too
  kids["plant"] = std::make_unique<Child>(run.exe("plant"), pargs, run.dir + "/plant.log");
  const int plant_rc = kids["plant"]->waitExit(60s);
  EXPECT_EQ(plant_rc, 0) << name;
  if (plant_rc != 0) reportStall(run.dir, {"plant", "reference", "disturbance", "supervisor", "fuzzy", "mpc"});
  for (const char* s : {"reference", "disturbance", "supervisor", "fuzzy", "mpc"})
    EXPECT_EQ(kids[s]->waitExit(15s), 0) << name << " " << s;
  if (peer) {
    // The peer is this test's tool, not the product: its report (written before its DDS
    // teardown) is what is checked. Its teardown outlived 15 s in 2 of about 55 runs beside
    // three busy loops (not investigated), so a slow exit is reported, not failed.
    const int peer_rc = peer->waitExit(30s);
    if (peer_rc != 0)
      std::printf("REPORT flood peer: exit %d (see %s/flood.log)\n", peer_rc, run.dir.c_str());
    if (peer_report != nullptr) *peer_report = readJson(run.dir + "/flood.json");
  }
  // With the hostile peer the observer sees its garbage too; states come from the plant only.
  EXPECT_EQ(hostile ? observer.nonFiniteStates() : observer.nonFinite(), 0u) << name;
  nlohmann::json out = run.stats("plant");
  if (!out.is_object()) out = nlohmann::json::object();  // no stats file: the checks below say so
  out["mpc"] = run.stats("mpc");
  out["fuzzy"] = run.stats("fuzzy");
  out["supervisor"] = run.stats("supervisor");
  out["disturbance_service"] = run.stats("disturbance");
  // A service whose final state never came ends 2 s after the plant left (PlantGoneWatch);
  // count it, so a run that needed it says so.
  for (const char* s : {"mpc", "fuzzy", "supervisor", "reference", "disturbance"}) {
    const nlohmann::json st = run.stats(s);
    if (st.is_object() && st.value("final_state_missing", false))
      std::printf("REPORT %s %s: ended without the plant's final state (plant gone)\n",
                  name.c_str(), s);
  }
  return out;
}

TEST(Reliability, LockstepHostileFloodIsFilteredAndChangesNothing) {
  const nlohmann::json clean = lockstepRun("hostile_clean", uvms::testing::domain(0), false, nullptr);
  nlohmann::json flood;
  const nlohmann::json dirty = lockstepRun("hostile_flood", uvms::testing::domain(1), true, &flood);
  ASSERT_TRUE(clean.contains("final_state") && dirty.contains("final_state"));
  ASSERT_TRUE(dirty.at("completed").get<bool>());
  for (const char* v : {"q", "qd"})
    for (int i = 0; i < 4; ++i) {
      const double a = clean.at("final_state").at(v).at(i).get<double>();
      const double b = dirty.at("final_state").at(v).at(i).get<double>();
      EXPECT_EQ(a, b) << "final " << v << "[" << i << "] differs: garbage reached the plant";
    }
  EXPECT_EQ(clean.at("steps"), dirty.at("steps"));
  ASSERT_TRUE(flood.is_object()) << "no flood report";
  const auto& cmd = dirty.at("commands");
  const auto& dist = dirty.at("disturbances");
  std::printf("REPORT hostile flood: sent %s\n", flood.dump().c_str());
  std::printf("REPORT plant: commands %s, disturbances %s, foreign vehicle %llu, stale %llu, "
              "duplicates %llu\n",
              cmd.dump().c_str(), dist.dump().c_str(),
              static_cast<unsigned long long>(dirty.at("foreign_vehicle").get<std::uint64_t>()),
              static_cast<unsigned long long>(dirty.at("stale").get<std::uint64_t>()),
              static_cast<unsigned long long>(dirty.at("duplicates").get<std::uint64_t>()));
  std::printf("REPORT mpc rejected references %s and compensations %s, fuzzy rejected "
              "references %s, supervisor requests rejected %s\n",
              dirty.at("mpc").value("rejected_references", nlohmann::json()).dump().c_str(),
              dirty.at("mpc").value("rejected_compensations", nlohmann::json()).dump().c_str(),
              dirty.at("fuzzy").value("rejected_references", nlohmann::json()).dump().c_str(),
              dirty.at("supervisor").value("requests_rejected", nlohmann::json()).dump().c_str());
  EXPECT_GT(cmd.at("rejected_non_finite").get<std::uint64_t>(), 0u);
  EXPECT_GT(dist.at("rejected_non_finite").get<std::uint64_t>(), 0u);
  // The flood writes other vehicles' commands and disturbances from inside vehicle 0's
  // partition; the plant counts and drops them.
  EXPECT_GT(dirty.at("foreign_vehicle").get<std::uint64_t>(), 0u);
  EXPECT_GT(dirty.at("stale").get<std::uint64_t>(), 0u);
  EXPECT_EQ(clean.at("commands").at("rejected_non_finite").get<std::uint64_t>(), 0u);
  EXPECT_GT(dirty.at("mpc").value("rejected_references", 0ULL), 0u);
  EXPECT_GT(dirty.at("mpc").value("rejected_compensations", 0ULL), 0u);
  EXPECT_EQ(clean.at("mpc").value("rejected_compensations", 1ULL), 0u);
  EXPECT_GT(dirty.at("supervisor").value("requests_rejected", 0ULL), 0u);
}

// The plant's scenario is one step shorter than everyone else's: it publishes state N - 1
// as its final state and leaves. To the other services that is exactly a lost
// PlantState(N) after they did their part of the last step (which load can cause), on
// demand. Each must end by itself (PlantGoneWatch), exit 0 and
// say so in its stats, instead of waiting for ever.
TEST(Reliability, LockstepServicesEndWhenThePlantLeavesWithoutItsFinalState) {
  LoopRun run = makeRun("plant_gone", uvms::testing::domain(), "lockstep", 0.6, 0.002);
  nlohmann::json short_scenario = readJson(run.scenario);
  short_scenario["duration"] = 0.598;  // 299 steps against the services' 300
  const std::string plant_scenario = run.dir + "/plant_scenario.json";
  std::ofstream(plant_scenario) << short_scenario.dump(2);
  std::map<std::string, std::unique_ptr<Child>> kids;
  const char* services[] = {"reference", "disturbance", "supervisor", "fuzzy", "mpc"};
  for (const char* s : services) kids[s] = run.start(s);
  std::vector<std::string> pargs = run.args("plant");
  for (std::size_t i = 0; i + 1 < pargs.size(); ++i) {
    if (pargs[i] == "--scenario") pargs[i + 1] = plant_scenario;
    if (pargs[i] == "--min-state-readers") pargs[i + 1] = "5";  // no observer here
  }
  kids["plant"] = std::make_unique<Child>(run.exe("plant"), pargs, run.dir + "/plant.log");
  ASSERT_EQ(kids["plant"]->waitExit(60s), 0);
  const auto plant_gone = Clock::now();
  for (const char* s : services) EXPECT_EQ(kids[s]->waitExit(20s), 0) << s;
  const double ended_s = std::chrono::duration<double>(Clock::now() - plant_gone).count();
  const nlohmann::json plant = run.stats("plant");
  ASSERT_TRUE(plant.is_object());
  EXPECT_EQ(plant.value("steps", 0ULL), 299u);
  for (const char* s : services) {
    const nlohmann::json st = run.stats(s);
    ASSERT_TRUE(st.is_object()) << s << " wrote no stats";
    EXPECT_TRUE(st.value("final_state_missing", false)) << s;
    EXPECT_TRUE(st.value("completed", false)) << s;
  }
  std::printf("REPORT plant gone after state 299 of 300: every service ended by itself, the "
              "last %.1f s after the plant exited\n", ended_s);
}

// MPC mode (weight zero) does not need the compensation, so nothing but Join::bound keeps the
// lockstep loop near a compensator that has stopped; past its state window (256 steps) the
// compensator would refuse the states it needs and the loop would stall for good at the
// switch to RMPF. Criteria, fixed before the first run: while the compensator is stopped the
// loop stops, fewer than 160 steps past the step seen when it stopped (half the window, 128,
// plus how far this test's view of the loop trails the compensator); after SIGCONT the run
// completes, every service exits 0 and the final state equals an unpaused run's bit for bit.
struct PausedRun {
  nlohmann::json plant;
  std::uint64_t at_pause = 0, held = 0, held_later = 0;
  std::map<std::string, int> exits;
};

PausedRun compensatorPauseRun(const std::string& name, std::uint32_t domain, bool pause) {
  LoopRun run = makeRun(name, domain, "lockstep", 1.2, 0.001, "mpc");
  nlohmann::json j = readJson(run.scenario);
  j["mode_plan"] = nlohmann::json::array({{{"time", 0.0}, {"mode", "mpc"}}, {{"time", 0.8}, {"mode", "rmpf"}}});
  std::ofstream(run.scenario) << j.dump(2);
  Observer observer(domain, kVehicle);  // the sixth PlantState reader the plant waits for
  std::map<std::string, std::unique_ptr<Child>> kids;
  const char* services[] = {"reference", "disturbance", "supervisor", "fuzzy", "mpc"};
  for (const char* s : services) kids[s] = run.start(s);
  kids["plant"] = run.start("plant");
  PausedRun out;
  if (pause) {
    if (!waitStep(observer, 100, 40s)) ADD_FAILURE() << name << ": the loop did not reach step 100";
    kids["fuzzy"]->signal(SIGSTOP);
    out.at_pause = observer.newestStep();
    // In about one run of five the loop first stalls ~1 s (Fast DDS's 1 s SHM health check
    // on the stopped reader's port) before it runs on to its bound, so it is read at 2 s
    // and again at 3 s, not at 1 s and 1.5 s, where such a run was caught mid-way.
    std::this_thread::sleep_for(2000ms);
    out.held = observer.newestStep();
    std::this_thread::sleep_for(1000ms);
    out.held_later = observer.newestStep();
    kids["fuzzy"]->signal(SIGCONT);
  }
  out.exits["plant"] = kids["plant"]->waitExit(60s);
  if (out.exits["plant"] != 0) reportStall(run.dir, {"plant", "reference", "disturbance", "supervisor", "fuzzy", "mpc"});
  for (const char* s : services) out.exits[s] = kids[s]->waitExit(20s);
  out.plant = run.stats("plant");
  return out;
}

TEST(Reliability, LockstepCompensatorStoppedInMpcModeHoldsTheLoopAndTheSwitchToRmpfRuns) {
  const PausedRun clean = compensatorPauseRun("fuzzy_pause_clean", uvms::testing::domain(0), false);
  const PausedRun paused = compensatorPauseRun("fuzzy_pause", uvms::testing::domain(1), true);
  std::printf("REPORT compensator stopped at loop step %llu: the loop held at %llu (1 s later %llu)\n",
              static_cast<unsigned long long>(paused.at_pause), static_cast<unsigned long long>(paused.held),
              static_cast<unsigned long long>(paused.held_later));
  EXPECT_LT(paused.held, paused.at_pause + 160);
  EXPECT_EQ(paused.held, paused.held_later) << "the loop went on without the compensator";
  for (const PausedRun* r : {&clean, &paused})
    for (const auto& [service, code] : r->exits) EXPECT_EQ(code, 0) << service;
  ASSERT_TRUE(clean.plant.is_object() && paused.plant.is_object());
  ASSERT_TRUE(paused.plant.value("completed", false)) << "the run did not complete after SIGCONT";
  for (const char* v : {"q", "qd"})
    for (int i = 0; i < 4; ++i)
      EXPECT_EQ(clean.plant.at("final_state").at(v).at(i).get<double>(),
                paused.plant.at("final_state").at(v).at(i).get<double>())
          << "final " << v << "[" << i << "] differs";
}

}  // namespace
}  // namespace uvms::reliability_test
