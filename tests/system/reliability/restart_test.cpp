// Restarts in a real-time run (docs/reliability.md, "Restarts"): kill -9 of the compensator,
// the reference generator or the disturbance injector, then the same executable started
// again with the same arguments. Each is detected by the supervisor's health view, the loop
// keeps commanding through the outage (no NaN anywhere), and the restarted service rejoins:
// its stream resumes and the health view shows it alive and progressing again. Then the
// plant: killed, it leaves every other service running, safe and stoppable; a restarted
// plant starts again at step 0 and holds until its step passes the old plant's last one.
// Timing is asserted with wide margins only.
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "harness.hpp"
#include <uvms/testing/domains.hpp>

namespace uvms::reliability_test {
namespace {

constexpr double kDt = 0.004;         // 250 Hz
constexpr double kDuration = 6.0;     // 1500 steps
constexpr std::uint64_t kSteps = 1500;

/// Waits until the supervisor's health view of `service` satisfies pred; ms since t0_ns,
/// or -1 at timeout.
template <class Pred>
double waitHealth(const Observer& o, const std::string& service, std::int64_t t0_ns,
                  std::chrono::seconds timeout, Pred pred, Observer::ServiceHealth& h) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (o.serviceHealth(service, h) && pred(h)) return static_cast<double>(nowNs() - t0_ns) * 1e-6;
    std::this_thread::sleep_for(10ms);
  }
  return -1.0;
}

/// The short real-time run every test here uses, with the short-lease QoS.
LoopRun realtimeRun(const std::string& name, std::uint32_t domain) {
  LoopRun run = makeRun(name, domain, "realtime", kDuration, kDt);
  run.qos = shortLeaseQos(run.dir);
  return run;
}

const std::vector<std::string> kOthers = {"reference", "disturbance", "supervisor", "fuzzy", "mpc"};

/// Every service, the plant last (it starts the loop once the others read its state).
std::map<std::string, std::unique_ptr<Child>> startLoop(const LoopRun& run) {
  std::map<std::string, std::unique_ptr<Child>> kids;
  for (const auto& s : kOthers) kids[s] = run.start(s);
  kids["plant"] = run.start("plant");
  return kids;
}

class RealtimeRestart : public ::testing::TestWithParam<const char*> {};

TEST_P(RealtimeRestart, KilledServiceIsDetectedTheLoopGoesOnAndItRejoins) {
  const std::string victim = GetParam();
  const auto domain = static_cast<std::uint32_t>(uvms::testing::domain());
  const LoopRun run = realtimeRun("restart_" + victim, domain);
  ASSERT_FALSE(run.qos.empty());
  Observer observer(run.domain, kVehicle, run.qos);
  auto kids = startLoop(run);
  ASSERT_TRUE(waitStep(observer, 250, 40s)) << "loop did not reach step 250 (see " << run.dir << ")";
  Observer::ServiceHealth h;
  ASSERT_GE(waitHealth(observer, victim, nowNs(), 10s,
                       [](const auto& x) { return x.alive && x.progressing; }, h),
            0.0)
      << victim << " never healthy before the kill: " << h.detail;
  const std::uint64_t kill_step = observer.newestStep();
  const std::int64_t kill_ns = nowNs();
  kids[victim]->crash();
  const double detect_ms = waitHealth(observer, victim, kill_ns, 6s,
                                      [](const auto& x) { return !(x.alive && x.progressing); }, h);
  const std::string detect_detail = h.detail;
  ASSERT_TRUE(waitStep(observer, kill_step + 250, 20s)) << "the loop stopped after the kill";
  const std::uint64_t restart_step = observer.newestStep();
  const std::int64_t restart_ns = nowNs();
  kids[victim] = run.start(victim);  // same arguments: it rejoins the running loop
  const double rejoin_ms = waitHealth(observer, victim, restart_ns, 15s,
                                      [](const auto& x) { return x.alive && x.progressing; }, h);
  const std::uint64_t rejoin_step = observer.newestStep();

  EXPECT_EQ(kids["plant"]->waitExit(40s), 0);
  for (const auto& s : kOthers) EXPECT_EQ(kids[s]->waitExit(10s), 0) << s;

  const nlohmann::json plant = run.stats("plant");
  ASSERT_TRUE(plant.is_object()) << "no plant.stats.json";
  EXPECT_TRUE(plant.at("completed").get<bool>());
  for (const auto& v : plant.at("final_state").at("q")) EXPECT_TRUE(std::isfinite(v.get<double>()));
  EXPECT_EQ(observer.nonFinite(), 0u) << "NaN or infinity in an observed signal";

  // Largest tracking error between the kill and the rejoin.
  double err_max[4] = {0, 0, 0, 0};
  for (const auto& row : observer.states()) {
    if (row.step <= kill_step || row.step > rejoin_step) continue;
    std::array<double, 4> ref{};
    if (!observer.reference(row.step, ref)) continue;
    for (int i = 0; i < 4; ++i) err_max[i] = std::max(err_max[i], std::abs(row.q[i] - ref[i]));
  }
  std::printf("REPORT restart %s: killed at step %llu, restarted at step %llu; health: unhealthy "
              "%.0f ms after the kill (%s), healthy again %.0f ms after the restart (step %llu)\n",
              victim.c_str(), static_cast<unsigned long long>(kill_step),
              static_cast<unsigned long long>(restart_step), detect_ms, detect_detail.c_str(),
              rejoin_ms, static_cast<unsigned long long>(rejoin_step));
  std::printf("REPORT restart %s: largest tracking error kill..rejoin: X %.3f m, Z %.3f m, pitch "
              "%.3f rad, link %.3f rad; plant hold episodes %zu, hold steps %llu\n",
              victim.c_str(), err_max[0], err_max[1], err_max[2], err_max[3],
              plant.at("failsafe").at("episodes").size(),
              static_cast<unsigned long long>(plant.at("failsafe").at("hold_steps").get<std::uint64_t>()));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(std::isfinite(err_max[i])) << kAxes[i];
  EXPECT_GE(detect_ms, 0.0) << "the health view never showed " << victim << " lost";
  EXPECT_LT(detect_ms, 6000.0);
  ASSERT_GE(rejoin_ms, 0.0) << "the health view never showed the restarted " << victim;
  expectFreshParticipantId(run.dir + "/" + victim + ".log");

  // The restarted service's own stream resumed (the stats file is the new instance's).
  const nlohmann::json mine = run.stats(victim);
  ASSERT_TRUE(mine.is_object()) << "no " << victim << ".stats.json from the restarted instance";
  if (victim == "reference" || victim == "disturbance") {
    const auto steps = victim == "reference" ? observer.referenceSteps() : observer.disturbanceSteps();
    ASSERT_FALSE(steps.empty());
    const auto after = std::count_if(steps.begin(), steps.end(),
                                     [&](std::uint64_t k) { return k > rejoin_step; });
    std::printf("REPORT restart %s: %ld samples for steps after the rejoin, newest step %llu of %llu\n",
                victim.c_str(), static_cast<long>(after),
                static_cast<unsigned long long>(steps.back()),
                static_cast<unsigned long long>(kSteps));
    EXPECT_GT(after, 100) << "the restarted " << victim << " published little";
    EXPECT_GE(steps.back() + 5, kSteps - 1) << "its stream did not reach the end of the run";
  } else {  // fuzzy: plain MPC once the compensation is too old, RMPF again after the rejoin
    const nlohmann::json mpc = run.stats("mpc");
    ASSERT_TRUE(mpc.is_object());
    const double max_age_ms = mpc.at("compensation_max_age_ms").get<double>();
    // The default wait: a fifth of the tick period (mpc_service.hpp).
    EXPECT_DOUBLE_EQ(mpc.at("compensation_wait_us").get<double>(), 0.2e6 / run.rate_hz);
    const auto age_steps = static_cast<std::uint64_t>(max_age_ms * 1e-3 / kDt);
    long plain = 0, compensated_during = 0, after = 0, compensated_after = 0;
    for (std::uint64_t k = kill_step + age_steps + 25; k < restart_step; ++k) {
      double w = 0.0;
      if (!observer.commandWeight(k, w)) continue;
      (w == 0.0 ? plain : compensated_during) += 1;
    }
    for (std::uint64_t k = rejoin_step + 25; k < kSteps; ++k) {
      double w = 0.0;
      if (!observer.commandWeight(k, w)) continue;
      ++after;
      if (w == 1.0) ++compensated_after;
    }
    std::printf("REPORT restart fuzzy: outage commands plain MPC %ld, still compensated %ld; after "
                "the rejoin %ld of %ld commands compensated; mpc: expired %llu, stale %llu, "
                "episodes %llu\n",
                plain, compensated_during, compensated_after, after,
                static_cast<unsigned long long>(mpc.at("expired_compensations").get<std::uint64_t>()),
                static_cast<unsigned long long>(mpc.at("stale_compensations").get<std::uint64_t>()),
                static_cast<unsigned long long>(mpc.at("compensation_expiry_episodes").get<std::uint64_t>()));
    EXPECT_GT(plain, 100) << "commands kept a stale compensation";
    EXPECT_EQ(compensated_during, 0) << "a compensation older than the bound was used";
    EXPECT_GE(mpc.at("compensation_expiry_episodes").get<std::uint64_t>(), 1u);
    ASSERT_GT(after, 100);
    EXPECT_GE(compensated_after, after * 9 / 10) << "RMPF did not resume after the rejoin";
  }
}

INSTANTIATE_TEST_SUITE_P(Services, RealtimeRestart,
                         ::testing::Values("fuzzy", "reference", "disturbance"),
                         [](const auto& p) { return std::string(p.param); });

// The plant is the simulated vehicle: its state cannot be recovered from the network, and a
// restarted plant starts again from the scenario's initial state at step 0. The realtime
// services follow the newest step they have seen, so they ignore the new plant (which holds
// by its own fail-safe) until its step passes the old plant's last one; then they command
// it as usual. (To repeat an experiment, relaunch the run.)
TEST(Reliability, RealtimePlantKillIsSafeAndARestartedPlantHoldsUntilPastTheOldStep) {
  const LoopRun run = realtimeRun("restart_plant", 127);
  ASSERT_FALSE(run.qos.empty());
  Observer observer(run.domain, kVehicle, run.qos);
  auto kids = startLoop(run);
  ASSERT_TRUE(waitStep(observer, 250, 40s)) << "loop did not reach step 250 (see " << run.dir << ")";
  const std::uint64_t kill_step = observer.newestStep();
  const std::int64_t kill_ns = nowNs();
  kids["plant"]->crash();
  Observer::ServiceHealth h;
  const double detect_ms = waitHealth(observer, "plant", kill_ns, 6s,
                                      [](const auto& x) { return !x.alive; }, h);
  const std::string detail = h.detail;
  std::this_thread::sleep_for(500ms);
  const std::uint64_t commands_then = observer.commands();
  std::this_thread::sleep_for(1000ms);
  const std::uint64_t commands_later = observer.commands();

  const std::int64_t restart_ns = nowNs();
  kids["plant"] = run.start("plant");  // a new trajectory from step 0
  // Long enough for the new plant to pass the old one's last step (~1 s at 250 Hz).
  std::this_thread::sleep_for(4000ms);
  std::uint64_t new_states = 0, newest_new = 0;
  for (const auto& row : observer.states())
    if (row.arrival_ns > restart_ns) ++new_states, newest_new = std::max(newest_new, row.step);
  for (auto& [name, kid] : kids) kid->signal(SIGTERM);
  for (auto& [name, kid] : kids) EXPECT_EQ(kid->waitExit(15s), 0) << name << " on SIGTERM";
  const nlohmann::json plant = run.stats("plant");  // the new plant's
  ASSERT_TRUE(plant.is_object());
  std::printf("REPORT restart plant: killed at step %llu; health: plant not alive %.0f ms after "
              "the kill (%s); commands in the 1 s after the kill +0.5 s: %llu; the restarted "
              "plant published %llu states (through step %llu), hold episodes %zu, in hold at "
              "the end %s\n",
              static_cast<unsigned long long>(kill_step), detect_ms, detail.c_str(),
              static_cast<unsigned long long>(commands_later - commands_then),
              static_cast<unsigned long long>(new_states), static_cast<unsigned long long>(newest_new),
              plant.at("failsafe").at("episodes").size(),
              plant.at("failsafe").at("in_hold_at_end").get<bool>() ? "yes" : "no");
  EXPECT_GE(detect_ms, 0.0) << "the health view never showed the plant lost";
  EXPECT_LT(detect_ms, 6000.0);
  EXPECT_EQ(commands_later, commands_then) << "commands without a plant state";
  EXPECT_GT(newest_new, kill_step + 100) << "the restarted plant did not run";
  expectFreshParticipantId(run.dir + "/plant.log");
  // Held from its start (nobody commands steps older than those already seen) until its
  // step passed the old plant's last one; then commanded as usual.
  const auto& episodes = plant.at("failsafe").at("episodes");
  ASSERT_GE(episodes.size(), 1u) << plant.at("failsafe").dump();
  const auto& first = episodes.at(0);
  std::printf("REPORT restart plant: first hold of the new plant steps %llu..%s\n",
              static_cast<unsigned long long>(first.at("start_step").get<std::uint64_t>()),
              first.at("end_step").is_null() ? "(never released)"
                                             : std::to_string(first.at("end_step").get<std::uint64_t>()).c_str());
  EXPECT_LE(first.at("start_step").get<std::uint64_t>(), 10u);
  ASSERT_FALSE(first.at("end_step").is_null()) << "never commanded again";
  EXPECT_GE(first.at("end_step").get<std::uint64_t>() + 3, kill_step)
      << "commanded before its step passed the old plant's";
  EXPECT_LE(first.at("end_step").get<std::uint64_t>(), kill_step + 100);
  EXPECT_EQ(observer.nonFinite(), 0u) << "NaN or infinity in an observed signal";
}

}  // namespace
}  // namespace uvms::reliability_test
