// Anti-wind-up across a stall: a real-time run whose mpc is stopped (SIGSTOP) for 5 s and
// resumed (SIGCONT) while the compensator keeps running and the plant holds. Criterion, fixed
// before the first run (issue "No input can hurt the vehicle"): on every axis the commands of
// the first 250 ms after the plant leaves its hold are within 1.5x the largest command of a
// clean run of the same scenario. The scenario is the paper's at 250 Hz with its physical
// actuator limits. Labelled slow: two 16 s runs.
#include <csignal>

#include <gtest/gtest.h>

#include "harness.hpp"
#include "recording.hpp"
#include <uvms/testing/domains.hpp>

namespace uvms::reliability_test {
namespace {

constexpr double kDuration = 16.0;
constexpr double kDt = 0.004;
constexpr double kStallAt = 4.0;   // [s] of the run
constexpr double kStallFor = 5.0;  // [s]
constexpr double kFirst = 0.25;    // "the first commands": this long after the hold ends [s]

struct StallRun {
  std::vector<sim::Sample> rows;
  nlohmann::json plant;
  std::map<std::string, int> exits;
};

// victim: the service stopped for kStallFor at kStallAt ("": none).
StallRun run(const std::string& name, std::uint32_t domain, const std::string& victim, double stall_for = kStallFor) {
  LoopRun r = makeRun(name, domain, "realtime", kDuration, kDt);
  nlohmann::json j = readJson(r.scenario);
  j["safety"].erase("actuator_limit");  // the paper vehicle's (docs/model.md)
  j["safety"].erase("disturbance_limit");
  std::ofstream(r.scenario) << j.dump(2);
  StallRun out;
  Observer observer(domain, kVehicle);
  std::map<std::string, std::unique_ptr<Child>> kids;
  const char* const services[] = {"reference", "disturbance", "supervisor", "fuzzy", "mpc", "recorder"};
  for (const char* s : services) kids[s] = r.start(s);
  kids["plant"] = r.start("plant");
  if (!victim.empty()) {
    const auto at = static_cast<std::uint64_t>(kStallAt / kDt);
    if (!waitStep(observer, at, 60s)) ADD_FAILURE() << "the loop did not reach step " << at;
    kids[victim]->signal(SIGSTOP);
    std::this_thread::sleep_for(std::chrono::duration<double>(stall_for));
    kids[victim]->signal(SIGCONT);
  }
  out.exits["plant"] = kids["plant"]->waitExit(std::chrono::seconds(static_cast<int>(kDuration) + 60));
  for (const char* s : services) out.exits[s] = kids[s]->waitExit(30s);
  out.plant = r.stats("plant");
  out.rows = readRecording(r.dir + "/stats/recording.csv");
  return out;
}

TEST(StallRealtime, AfterAFiveSecondStallOfMpcTheFirstCommandsStayWithinOneAndAHalfTimesTheCleanPeak) {
  const StallRun clean = run("stall_clean", uvms::testing::domain(0), "");
  const StallRun stalled = run("stall_mpc", uvms::testing::domain(1), "mpc");
  for (const StallRun* r : {&clean, &stalled})
    for (const auto& [service, code] : r->exits) EXPECT_EQ(code, 0) << service;
  ASSERT_FALSE(clean.rows.empty());
  ASSERT_FALSE(stalled.rows.empty());
  double clean_peak[4] = {0, 0, 0, 0};
  for (const sim::Sample& s : clean.rows)
    for (int i = 0; i < 4; ++i) clean_peak[i] = std::max(clean_peak[i], std::abs(s.tau[i]));
  // The hold the stall caused: the longest run of held rows after the stall began.
  long hold_end = -1;
  long run_start = -1, best_len = 0;
  for (const sim::Sample& s : stalled.rows) {
    if (s.t < kStallAt - 0.5) continue;
    if (s.held) {
      if (run_start < 0) run_start = s.step;
    } else if (run_start >= 0) {
      if (s.step - run_start > best_len) {
        best_len = s.step - run_start;
        hold_end = s.step;
      }
      run_start = -1;
    }
  }
  ASSERT_GE(hold_end, 0) << "no hold after the stall";
  EXPECT_GT(static_cast<double>(best_len) * kDt, kStallFor * 0.8) << "the hold did not last the stall";
  double after[4] = {0, 0, 0, 0};
  double dest_max = 0.0;
  for (const sim::Sample& s : stalled.rows) {
    if (s.step < hold_end || static_cast<double>(s.step - hold_end) * kDt > kFirst) continue;
    for (int i = 0; i < 4; ++i) after[i] = std::max(after[i], std::abs(s.tau[i]));
    dest_max = std::max(dest_max, s.delta_est.cwiseAbs().maxCoeff());
  }
  std::printf("REPORT stall: hold %.2f s, ended at step %ld; plant pauses %s skipped %s\n",
              static_cast<double>(best_len) * kDt, hold_end, stalled.plant.value("pauses", nlohmann::json()).dump().c_str(),
              stalled.plant.value("skipped_steps", nlohmann::json()).dump().c_str());
  for (int i = 0; i < 4; ++i) {
    std::printf("REPORT stall %s: first commands after the hold peak %.1f, clean run peak %.1f (ratio %.2f)\n",
                kAxes[i], after[i], clean_peak[i], after[i] / clean_peak[i]);
    EXPECT_LE(after[i], 1.5 * clean_peak[i]) << kAxes[i];
  }
  std::printf("REPORT stall: largest |delta_est| in those commands %.1f\n", dest_max);
}

// A paused plant resumes from now: the steps it missed are skipped and counted, never
// integrated in a burst, and every step it integrates is recorded. Criteria, fixed before the
// first run: one pause counted with 2.5 s +- 20 % of skipped steps; no two recorded steps
// after the pause are closer in wall time than the burst the issue measured would put them
// (the recording has no wall time, so: the rows are the steps integrated, N - skipped);
// the run completes.
TEST(PauseRealtime, APausedPlantSkipsTheMissedStepsInsteadOfABurstAndRecordsEveryStepItIntegrates) {
  const double pause = 2.5;
  const StallRun paused = run("pause_plant", uvms::testing::domain(0), "plant", pause);
  for (const auto& [service, code] : paused.exits) EXPECT_EQ(code, 0) << service;
  ASSERT_TRUE(paused.plant.is_object());
  EXPECT_TRUE(paused.plant.at("completed").get<bool>());
  const auto skipped = paused.plant.at("skipped_steps").get<std::uint64_t>();
  std::printf("REPORT pause: plant pauses %s, skipped steps %llu (pause %.1f s = %.0f steps), rows %zu\n",
              paused.plant.at("pauses").dump().c_str(), static_cast<unsigned long long>(skipped), pause, pause / kDt,
              paused.rows.size());
  EXPECT_GE(paused.plant.at("pauses").get<std::uint64_t>(), 1u);
  EXPECT_NEAR(static_cast<double>(skipped), pause / kDt, 0.2 * pause / kDt);
  const auto n = static_cast<std::uint64_t>(std::lround(kDuration / kDt));
  EXPECT_EQ(paused.rows.size(), n - skipped) << "a step the plant integrated is missing from the recording";
}

}  // namespace
}  // namespace uvms::reliability_test
