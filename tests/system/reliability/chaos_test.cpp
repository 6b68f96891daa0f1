// Chaos: uvms-launch runs the loop in real time while this test kills (SIGKILL) each of the
// five restartable services once, 3 s apart. Criteria, fixed before the first run (issue "No
// input can hurt the vehicle"): the run completes (uvms-launch exit 0, every process's last
// instance exit 0), launch.json counts the five restarts, the plant's stats show the holds
// and their ends (the rejoins), the restarted services complete the run, and the largest
// tracking error over the last 4 s (after the last rejoin) is within 2x the clean run's over
// the same window. Labelled slow: two 30 s runs.
#include <csignal>

#include <gtest/gtest.h>

#include "harness.hpp"
#include "recording.hpp"
#include <uvms/testing/domains.hpp>

namespace uvms::reliability_test {
namespace {

constexpr double kDuration = 30.0;
constexpr double kDt = 0.004;
constexpr double kTail = 4.0;
const char* const kVictims[] = {"mpc", "fuzzy", "reference", "disturbance", "supervisor"};

std::string fileText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// pid of the process `comm` started with UVMS_RUN_ID=run_id (this test's run only), or -1.
pid_t pidOf(const std::string& run_id, const std::string& comm) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string env = fileText(e.path() / "environ");
    if (env.find(std::string("UVMS_RUN_ID=") + run_id + '\0') == std::string::npos) continue;
    std::ifstream comm_in(e.path() / "comm");
    std::string c;
    std::getline(comm_in, c);
    if (c == comm) return static_cast<pid_t>(std::stol(name));
  }
  return -1;
}

struct ChaosRun {
  int exit_code = -1;
  nlohmann::json launch;
  nlohmann::json plant;
  std::map<std::string, nlohmann::json> stats;
  std::array<double, 4> tail_error{};
  std::vector<std::string> not_killed;
};

ChaosRun launch(const std::string& name, std::uint32_t domain, bool chaos) {
  LoopRun r = makeRun(name, domain, "realtime", kDuration, kDt);
  ChaosRun out;
  Child launcher(UVMS_LAUNCH,
                 {"run", "--scenario", r.scenario, "--out", r.dir + "/run", "--clock", "realtime", "--rate-hz",
                  "250", "--domain", std::to_string(domain), "--run-id", name, "--timeout",
                  std::to_string(static_cast<int>(kDuration) + 90), "--rt-priority", "20"},
                 r.dir + "/launch.log");
  if (chaos) {
    std::this_thread::sleep_for(6s);  // start-up and a few seconds of loop
    for (const char* victim : kVictims) {
      const std::string comm = std::string("uvms-") + victim;
      const pid_t pid = pidOf(name, comm.substr(0, 15));
      if (pid > 0) kill(pid, SIGKILL);
      else out.not_killed.push_back(victim);
      std::this_thread::sleep_for(3s);
    }
  }
  out.exit_code = launcher.waitExit(std::chrono::seconds(static_cast<int>(kDuration) + 120));
  out.launch = readJson(r.dir + "/run/launch.json");
  for (const char* s : {"plant", "mpc", "fuzzy", "reference", "disturbance", "supervisor"})
    out.stats[s] = readJson(r.dir + "/run/stats/" + s + ".stats.json");
  out.tail_error = largestError(readRecording(r.dir + "/run/run.csv"), kDuration - kTail);
  return out;
}

// The services run with --rt-priority 20 (SCHED_FIFO), as on a vehicle's computer: the
// test is about restarts, and with the default scheduler a loaded 2-core machine starves
// the loop into holds inside the compared window (2 of 8 runs at load 10-13 failed the tail
// criterion that way, Z 0.013 and 0.018 m against bounds of 0.010 and 0.011; with priority
// 6 of 6 at load 8-12 held once, for the mpc kill, and matched the clean run).
TEST(ChaosRealtime, EveryServiceKilledOnceRestartsRejoinsAndTrackingRecovers) {
  const ChaosRun clean = launch("chaos_clean", uvms::testing::domain(0), false);
  const ChaosRun chaos = launch("chaos_kill", uvms::testing::domain(1), true);
  EXPECT_EQ(clean.exit_code, 0);
  EXPECT_EQ(chaos.exit_code, 0) << "see the run's launch.log";
  EXPECT_TRUE(chaos.not_killed.empty()) << "not found to kill: " << chaos.not_killed.size();
  ASSERT_TRUE(chaos.launch.is_object()) << "no launch.json";
  EXPECT_EQ(chaos.launch.value("restarts", 0), 5);
  for (const auto& p : chaos.launch.at("processes")) {
    std::printf("REPORT chaos %s: restarts %d, last instance %s\n", p.at("name").get<std::string>().c_str(),
                p.value("restarts", 0), p.at("result").get<std::string>().c_str());
    EXPECT_EQ(p.at("exit_code").get<int>(), 0) << p.at("name");
  }
  const nlohmann::json& plant = chaos.stats.at("plant");
  ASSERT_TRUE(plant.is_object());
  EXPECT_TRUE(plant.at("completed").get<bool>());
  const auto& fs_json = plant.at("failsafe");
  std::printf("REPORT chaos plant: hold episodes %s, hold steps %s\n", fs_json.at("hold_episodes").dump().c_str(),
              fs_json.at("hold_steps").dump().c_str());
  EXPECT_GE(fs_json.at("hold_episodes").get<int>(), 1) << "the mpc kill caused no hold";
  for (const auto& e : fs_json.at("episodes")) EXPECT_FALSE(e.at("end_step").is_null()) << "a hold never ended";
  for (const char* s : kVictims) {
    ASSERT_TRUE(chaos.stats.at(s).is_object()) << s;
    EXPECT_TRUE(chaos.stats.at(s).value("completed", false)) << s << " (restarted) did not complete the run";
  }
  for (int i = 0; i < 4; ++i) {
    std::printf("REPORT chaos tail error %s: %.4f (clean %.4f)\n", kAxes[i], chaos.tail_error[i], clean.tail_error[i]);
    EXPECT_LE(chaos.tail_error[i], std::max(2.0 * clean.tail_error[i], 0.01)) << kAxes[i];
  }
}

// Shared memory with several runs on one machine: run A is killed (launcher and services,
// SIGKILL) while run B goes on; run C then starts on A's domain while B still runs.
// Criteria, fixed before the first run: B and C complete with exit 0 (B's files were not
// removed under it, and C's start did not fail because of A's), C's launcher removed the
// files A's dead processes left, and no file of A's domain is left once C is done.
TEST(SharedMemoryRuns, AKilledRunsFilesGoNeverALiveRunsAndALaunchNeverFailsBecauseOfThem) {
  auto launchRun = [](const std::string& name, std::uint32_t domain, double duration) {
    LoopRun r = makeRun(name, domain, "realtime", duration, kDt);
    auto c = std::make_unique<Child>(
        UVMS_LAUNCH,
        std::vector<std::string>{"run", "--scenario", r.scenario, "--out", r.dir + "/run", "--clock", "realtime",
                                 "--rate-hz", "250", "--domain", std::to_string(domain), "--run-id", name,
                                 "--qos", std::string(UVMS_QOS_DIR) + "/shm_udp.xml"},
        r.dir + "/launch.log");
    return std::make_pair(std::move(c), r.dir);
  };
  auto [a, a_dir] = launchRun("shm_a", uvms::testing::domain(2), 30.0);
  auto [b, b_dir] = launchRun("shm_b", uvms::testing::domain(3), 20.0);
  std::this_thread::sleep_for(6s);
  for (const char* s : {"uvms-plant", "uvms-mpc", "uvms-fuzzy", "uvms-reference", "uvms-disturbanc",
                        "uvms-supervisor", "uvms-recorder"}) {
    const pid_t pid = pidOf("shm_a", s);
    if (pid > 0) kill(pid, SIGKILL);
  }
  a->crash();
  auto [c, c_dir] = launchRun("shm_c", uvms::testing::domain(2), 6.0);
  EXPECT_EQ(c->waitExit(120s), 0) << "a launch on the killed run's domain failed (see " << c_dir << ")";
  EXPECT_EQ(b->waitExit(120s), 0) << "the live run failed beside the others (see " << b_dir << ")";
  const nlohmann::json lc = readJson(c_dir + "/run/launch.json");
  const std::string log = fileText(c_dir + "/launch.log");
  std::printf("REPORT shm: run C %s\n", log.find("removed") != std::string::npos ? "removed the dead run's files"
                                                                                 : "found nothing to remove");
  EXPECT_NE(log.find("file(s) of dead processes of domain " + std::to_string(uvms::testing::domain(2))), std::string::npos)
      << "C removed none of A's files (see " << c_dir << "/launch.log)";
  ASSERT_TRUE(lc.is_object());
  EXPECT_TRUE(lc.at("shm").at("left_behind").empty()) << lc.at("shm").dump();
}

}  // namespace
}  // namespace uvms::reliability_test
