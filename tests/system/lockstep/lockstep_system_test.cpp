// Multi-process system tests of the distributed loop (issue 3): real uvms-launch runs of
// the recorder and the six services over DDS, each on its own domain.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/sim/runner.hpp>
#include <uvms/testing/domains.hpp>

namespace fs = std::filesystem;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

const std::string kLaunch = UVMS_LAUNCH;
const std::string kPaper = UVMS_PAPER_JSON;
const std::string kWork = UVMS_TEST_WORK_DIR;

fs::path freshDir(const std::string& name) {
  const fs::path p = fs::path(kWork) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// The paper scenario with another duration, written into dir.
std::string shortScenario(const fs::path& dir, double duration) {
  std::ifstream in(kPaper);
  json j = json::parse(in);
  j["duration"] = duration;
  // The metric windows must lie inside the run (they do not change the loop).
  if (duration <= 10.0) {
    j["link_switch_time"] = duration / 2;
    j["pitch_window"] = duration / 2;
  }
  const fs::path out = dir / "scenario.json";
  std::ofstream(out) << j.dump(2);
  return out.string();
}

json readJson(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

/// Starts argv (stdout+stderr to log) with extra environment; returns its pid.
pid_t start(const std::vector<std::string>& args, const std::string& log,
            const std::vector<std::string>& env = {}) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* f = std::freopen(log.c_str(), "w", stdout);
    (void)f;
    dup2(fileno(stdout), STDERR_FILENO);
    for (const auto& e : env) putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

/// Waits for pid at most timeout; returns the exit code, -sig if killed, -1000 on timeout
/// (the process is then SIGKILLed).
int waitExit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    std::this_thread::sleep_for(20ms);
  }
  kill(-pid, SIGKILL);
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1000;
}

int run(const std::vector<std::string>& args, const std::string& log, std::chrono::seconds timeout,
        const std::vector<std::string>& env = {}) {
  return waitExit(start(args, log, env), timeout);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Pids of live processes whose environment carries UVMS_RUN_ID=<run_id>.
std::vector<int> processesOfRun(const std::string& run_id) {
  std::vector<int> pids;
  const std::string needle = "UVMS_RUN_ID=" + run_id;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::isdigit(static_cast<unsigned char>(name[0]))) continue;
    const std::string env = slurp(e.path() / "environ");
    std::size_t pos = 0;
    while (pos < env.size()) {
      const std::size_t end = env.find('\0', pos);
      if (env.compare(pos, (end == std::string::npos ? env.size() : end) - pos, needle) == 0) {
        pids.push_back(std::stoi(name));
        break;
      }
      if (end == std::string::npos) break;
      pos = end + 1;
    }
  }
  return pids;
}

/// The last lines of every service log and stats file under root: what CI prints when a
/// run fails, since the run folder itself is gone with the CI machine.
std::string failureContext(const fs::path& root, std::size_t lines = 12) {
  std::string text;
  if (!fs::exists(root)) return text;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file() || (ext != ".log" && ext != ".json")) continue;
    std::vector<std::string> tail;
    std::ifstream in(e.path());
    for (std::string line; std::getline(in, line);) {
      tail.push_back(line);
      if (tail.size() > lines) tail.erase(tail.begin());
    }
    text += "---- " + e.path().string() + "\n";
    for (const auto& l : tail) text += l.substr(0, 300) + "\n";
  }
  return text;
}

class VectorSink final : public uvms::sim::SampleSink {
 public:
  void consume(const uvms::sim::Sample& s) override { rows.push_back(s); }
  std::vector<uvms::sim::Sample> rows;
};

/// max |a - b| over every logged numeric signal; rows must line up step by step.
double maxAbsDiff(const std::vector<uvms::sim::Sample>& a, const std::vector<uvms::sim::Sample>& b,
                  long* mode_mismatches) {
  if (a.size() != b.size()) return INFINITY;
  double m = 0.0;
  *mode_mismatches = 0;
  auto upd = [&](double x, double y) {
    const double d = x == y ? 0.0 : std::fabs(x - y);
    m = std::max(m, std::isnan(d) ? INFINITY : d);
  };
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].step != b[k].step) return INFINITY;
    if (a[k].mode != b[k].mode) ++*mode_mismatches;
    upd(a[k].t, b[k].t);
    upd(a[k].weight, b[k].weight);
    for (int i = 0; i < 4; ++i) {
      upd(a[k].q(i), b[k].q(i));
      upd(a[k].qd(i), b[k].qd(i));
      upd(a[k].q_d(i), b[k].q_d(i));
      upd(a[k].qd_d(i), b[k].qd_d(i));
      upd(a[k].tau(i), b[k].tau(i));
      upd(a[k].tau_mpc(i), b[k].tau_mpc(i));
      upd(a[k].delta_est(i), b[k].delta_est(i));
      upd(a[k].rho(i), b[k].rho(i));
      upd(a[k].u_fuzzy(i), b[k].u_fuzzy(i));
      upd(a[k].disturbance(i), b[k].disturbance(i));
    }
  }
  return m;
}

void expectCleanReport(const json& report) {
  for (const auto& p : report.at("processes")) {
    if (!p.at("started").get<bool>()) continue;
    EXPECT_EQ(p.at("exit_code").get<int>(), 0) << p.at("name") << ": " << p.at("result")
                                               << " (log " << p.at("log") << ")";
    EXPECT_EQ(p.at("signal").get<int>(), 0) << p.at("name");
    EXPECT_FALSE(p.at("sigkill_sent").get<bool>()) << p.at("name");
  }
  EXPECT_TRUE(report.at("shm").at("left_behind").empty()) << report.at("shm").dump();
}

}  // namespace

// (1) The paper scenario, shortened to 3 s (switch at 2 s inside, blend 0.5 s), run
// distributed in lockstep for MPC, RMPF and MPC -> RMPF equals runInProcess to 1e-9.
// (tools/demo runs the whole 20 s scenario the same way.)
TEST(LockstepSystem, DistributedEqualsInProcessForMpcRmpfAndSwitch) {
  const fs::path dir = freshDir("equals");
  // 3 s: each of the three runs is 3000 lockstep steps; a starved CI machine ran a step in
  // 7 ms at the median, and the exposure to Fast DDS stalls under such load (docs/qos.md)
  // grows with the steps.
  const std::string scenario = shortScenario(dir, 3.0);
  const fs::path out = dir / "paper";
  const int code = run({kLaunch, "paper", "--scenario", scenario, "--out", out.string(),
                        "--no-robustness", "--switch-time", "2", "--domain", std::to_string(uvms::testing::domain()), "--timeout", "400"},
                       (dir / "launch.log").string(), std::chrono::seconds(1300));
  ASSERT_EQ(code, 0) << slurp(dir / "launch.log") << failureContext(out.string() + ".failed");
  EXPECT_EQ(slurp(dir / "launch.log").find("real-time x"), std::string::npos);  // not a terminal
  const json summary = readJson(out / "summary.json");
  const json& diff = summary.at("lockstep_vs_inprocess_max_abs_diff");
  for (const char* name : {"mpc", "rmpf", "switch"}) {
    SCOPED_TRACE(name);
    const json& r = diff.at("per_run").at(name);
    EXPECT_EQ(r.at("rows").at(0).get<long>(), 3000);
    EXPECT_EQ(r.at("rows").at(1).get<long>(), 3000);
    EXPECT_EQ(r.at("mode_mismatches").get<long>(), 0);
    ASSERT_TRUE(r.at("max_abs_diff").is_number()) << r.dump();
    EXPECT_LE(r.at("max_abs_diff").get<double>(), 1e-9) << r.at("signals").dump();
    EXPECT_TRUE(fs::exists(out / (std::string(name) + ".csv")));
    EXPECT_TRUE(fs::exists(out / "inprocess" / (std::string(name) + ".csv")));
  }
  EXPECT_LE(diff.at("max").get<double>(), 1e-9);
  EXPECT_EQ(summary.at("switch").at("switch_step").get<long>(), 2000);
  EXPECT_TRUE(summary.at("runs").contains("switch"));
  EXPECT_FALSE(fs::exists(out.string() + ".failed"));
}

// The supervisor follows the plant's progress stream (every 4th state in lockstep, and the
// final one) and checks tracking against the mission trajectory it computes itself: its
// largest error per axis is the recording's (written from the reference service's samples)
// at exactly those states, bit for bit.
TEST(LockstepSystem, SupervisorTrackingIsTheRecordingsAtTheProgressSteps) {
  const fs::path dir = freshDir("tracking");
  const std::string scenario = shortScenario(dir, 1.001);  // N = 1001: the final state is off the period
  const fs::path out = dir / "run";
  ASSERT_EQ(run({kLaunch, "run", "--scenario", scenario, "--out", out.string(), "--mode-plan", "0:mpc", "--domain",
                 std::to_string(uvms::testing::domain()), "--timeout", "300"},
                (dir / "launch.log").string(), std::chrono::seconds(400)),
            0)
      << slurp(dir / "launch.log");
  const auto rows = uvms::io::readCsv((out / "run.csv").string());
  const std::size_t n = rows.size();
  ASSERT_EQ(n, 1001u);
  const json plant = readJson(out / "stats" / "plant.stats.json");
  const json sup = readJson(out / "stats" / "supervisor.stats.json");
  EXPECT_EQ(plant.at("progress").at("period_steps").get<int>(), 4);
  EXPECT_EQ(plant.at("progress").at("published").get<std::size_t>(), (n - 1) / 4 + 2);  // 0, 4, .., 1000, 1001
  EXPECT_EQ(sup.at("tracking").at("checks").get<std::size_t>(), (n - 1) / 4 + 2);
  // The final state N is not a row: its error from the plant's final state and the
  // scenario's trajectory at t_N.
  const uvms::sim::Scenario sc = uvms::config::loadScenarioFile(scenario);
  uvms::control::Reference r;
  sc.reference.evaluate(static_cast<double>(n) * sc.dt, r);
  for (int i = 0; i < 4; ++i) {
    double expected = std::abs(plant.at("final_state").at("q").at(i).get<double>() - r.q[i]);
    for (std::size_t k = 0; k < n; k += 4) expected = std::max(expected, std::abs(rows[k].q[i] - rows[k].q_d[i]));
    EXPECT_EQ(sup.at("tracking").at("error_max").at(i).get<double>(), expected) << "axis " << i;
  }
}

// (2) Realtime run in MPC; `uvmsctl mode rmpf` mid-run is acknowledged, the status shows
// rmpf and the commands switch to RMPF (weight ramps to 1).
TEST(LockstepSystem, ModeSwitchAtRuntimeInRealtime) {
#ifndef UVMS_CTL
  GTEST_SKIP() << "uvmsctl is not built";
#else
  const fs::path dir = freshDir("mode_switch");
  const std::string scenario = shortScenario(dir, 12.0);
  const fs::path out = dir / "run";
  const std::string domain_env = "UVMS_DDS_DOMAIN=" + std::to_string(uvms::testing::domain());
  const pid_t launcher = start({kLaunch, "run", "--scenario", scenario, "--out", out.string(),
                                "--clock", "realtime", "--mode-plan", "0:mpc", "--domain", std::to_string(uvms::testing::domain()),
                                "--run-id", "lockstep-test-mode", "--timeout", "90"},
                               (dir / "launch.log").string());
  // Mid-run: the recorder is ready, the services have started, the plant is stepping.
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!fs::exists(out / "stats/recorder.ready") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(50ms);
  std::this_thread::sleep_for(3s);
  const int mode_code = run({UVMS_CTL, "mode", "rmpf", "--timeout", "5"},
                            (dir / "mode.log").string(), 30s, {domain_env});
  EXPECT_EQ(mode_code, 0) << slurp(dir / "mode.log");
  EXPECT_NE(slurp(dir / "mode.log").find("accepted"), std::string::npos) << slurp(dir / "mode.log");
  std::this_thread::sleep_for(1s);
  const int status_code = run({UVMS_CTL, "status", "--json", "--timeout", "5"},
                              (dir / "status.log").string(), 30s, {domain_env});
  EXPECT_EQ(status_code, 0) << slurp(dir / "status.log");
  const std::string status_text = slurp(dir / "status.log");
  const auto brace = status_text.find('{');
  ASSERT_NE(brace, std::string::npos) << status_text;
  const json status = json::parse(status_text.substr(brace), nullptr, false);
  ASSERT_FALSE(status.is_discarded()) << status_text;
  EXPECT_EQ(status.at("mode"), "rmpf") << status.dump();

  ASSERT_EQ(waitExit(launcher, 120s), 0) << slurp(dir / "launch.log");
  expectCleanReport(readJson(out / "launch.json"));
  const auto rows = uvms::io::readCsv((out / "run.csv").string());
  ASSERT_GT(rows.size(), 1000u);
  EXPECT_EQ(rows.front().mode, uvms::sim::Mode::kMpc);
  EXPECT_EQ(rows.front().weight, 0.0);
  EXPECT_EQ(rows.back().mode, uvms::sim::Mode::kRmpf);
  EXPECT_EQ(rows.back().weight, 1.0);
  // The commands really changed: the applied command differs from the MPC part at the end.
  EXPECT_GT((rows.back().tau - rows.back().tau_mpc).cwiseAbs().maxCoeff(), 0.0);
#endif
}

// (3) SIGTERM (or SIGHUP, a closed terminal) to the launcher mid-run: every service exits 0
// within 2 s, no process of the run is left, no Fast DDS SHM file is left behind.
static void expectSignalStopsEverythingCleanly(int sig, const std::string& tag) {
  const fs::path dir = freshDir(tag);
  const fs::path out = dir / "run";
  const std::string run_id = "lockstep-test-" + tag + "-" + std::to_string(getpid());
  const pid_t launcher = start({kLaunch, "run", "--scenario", kPaper, "--out", out.string(),
                                "--mode-plan", "0:rmpf", "--domain", std::to_string(uvms::testing::domain()), "--run-id", run_id,
                                "--timeout", "120"},
                               (dir / "launch.log").string());
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!fs::exists(out / "stats/recorder.ready") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(50ms);
  std::this_thread::sleep_for(4s);
  ASSERT_EQ(kill(launcher, sig), 0);
  const auto t_term = std::chrono::steady_clock::now();
  const int code = waitExit(launcher, 20s);
  const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_term).count();
  EXPECT_EQ(code, 0) << slurp(dir / "launch.log");
  EXPECT_LT(stop_s, 3.0);
  const json report = readJson(out / "launch.json");
  EXPECT_TRUE(report.at("interrupted").get<bool>());
  expectCleanReport(report);
  int started = 0;
  for (const auto& p : report.at("processes")) {
    if (!p.at("started").get<bool>()) continue;
    ++started;
    ASSERT_TRUE(p.contains("stop_latency_s")) << p.dump();
    EXPECT_LE(p.at("stop_latency_s").get<double>(), 2.0) << p.at("name");
  }
  EXPECT_EQ(started, 7);
  EXPECT_TRUE(processesOfRun(run_id).empty());
}

TEST(LockstepSystem, SigtermToLauncherStopsEverythingCleanly) {
  expectSignalStopsEverythingCleanly(SIGTERM, "shutdown");
}

TEST(LockstepSystem, SighupToLauncherStopsEverythingCleanly) {
  expectSignalStopsEverythingCleanly(SIGHUP, "hangup");
}

// (4) A late joiner: the MPC starts 2 s after the others; lockstep waits for it and the
// run still equals the in-process run. Also: a stale port file of the run's own domain
// (what a killed process leaves; nothing maps it) is removed before anything starts.
TEST(LockstepSystem, LateMpcStillGivesTheInProcessResult) {
  const fs::path dir = freshDir("late");
  const std::string scenario = shortScenario(dir, 3.0);
  const fs::path out = dir / "run";
  // Domain d's RTPS ports are 7400 + 250 d .. + 249 (the default port formula).
  const int domain = uvms::testing::domain(0);
  const auto portFile = [](int d, const char* tag) {
    return fs::path("/dev/shm/fastrtps_port" + std::to_string(7400 + 250 * d + 240) + tag);
  };
  const fs::path stale = portFile(domain, "_stale_test");
  std::ofstream(stale) << "x";
  const pid_t launcher = start({kLaunch, "run", "--scenario", scenario, "--out", out.string(),
                                "--mode-plan", "0:rmpf", "--late", "mpc:2", "--domain", std::to_string(domain),
                                "--timeout", "200", "--progress", "always"},
                               (dir / "launch.log").string());
  // A run on another domain leaves a port file meanwhile (ctest runs suites side by side):
  // not this run's leftover, so no exit 5.
  const fs::path foreign = portFile(uvms::testing::domain(1), "_lockstep_test");
  // So does a killed process of another run: a segment, whose name has no domain in it.
  const fs::path foreign_segment = fs::path("/dev/shm") / ("fastrtps_uvmsforeign" + std::to_string(getpid()));
  std::this_thread::sleep_for(1s);
  std::ofstream(foreign) << "x";
  std::ofstream(foreign_segment) << "x";
  const int code = waitExit(launcher, std::chrono::seconds(260));
  fs::remove(foreign);
  fs::remove(foreign_segment);
  ASSERT_EQ(code, 0) << slurp(dir / "launch.log");
  EXPECT_FALSE(fs::exists(stale));
  // --progress always: the status line, ending at 100 % (the log is no terminal, so the
  // other tests' default "auto" shows none: see (1)).
  EXPECT_NE(slurp(dir / "launch.log").find("t 3.00 / 3.00 s (100%)"), std::string::npos);
  // At least the planted one: /dev/shm is the machine's, and any dead process of this
  // domain (an earlier run's, killed) leaves files that go too.
  EXPECT_TRUE(std::regex_search(slurp(dir / "launch.log"),
                                std::regex("removed [1-9][0-9]* file\\(s\\) of dead processes of domain " +
                                           std::to_string(domain))))
      << slurp(dir / "launch.log");
  const json report = readJson(out / "launch.json");
  expectCleanReport(report);
  // Six participants start at the same moment and the mpc later: each SHM user logs the
  // RTPS participant id it took, and no two took the same (claim_participant_id; before it,
  // two services of one launch could both log "participant id 3"). The recorder talks UDP
  // only and leaves the id to Fast DDS.
  std::set<int> ids;
  int logged = 0;
  for (const auto& e : fs::directory_iterator(out / "logs")) {
    const std::string text = slurp(e.path());
    const std::string key = "participant id ";
    const auto at = text.find(key);
    if (at == std::string::npos || !std::isdigit(static_cast<unsigned char>(text[at + key.size()])))
      continue;
    ++logged;
    ids.insert(std::stoi(text.substr(at + key.size())));
  }
  EXPECT_EQ(logged, 6);
  EXPECT_NE(slurp(out / "logs" / "recorder.log").find("transports UDPv4 participant id automatic"), std::string::npos);
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(logged));
  for (const auto& p : report.at("processes"))
    if (p.at("name") == "mpc") {
      EXPECT_GE(p.at("delay_s").get<double>(), 2.0);
    }

  uvms::sim::Scenario s = uvms::config::loadScenarioFile(scenario);
  VectorSink inproc;
  uvms::sim::runInProcess(s, uvms::sim::ModePlan::constant(uvms::sim::Mode::kRmpf), inproc);
  const auto rows = uvms::io::readCsv((out / "run.csv").string());
  ASSERT_EQ(rows.size(), 3000u);
  long mode_mismatches = 0;
  EXPECT_LE(maxAbsDiff(rows, inproc.rows, &mode_mismatches), 1e-9);
  EXPECT_EQ(mode_mismatches, 0);
}

namespace {
/// The pid of the run's process whose command line starts with exe ("" if none).
int processOfRun(const std::string& run_id, const std::string& exe) {
  for (int pid : processesOfRun(run_id)) {
    const std::string cmd = slurp(fs::path("/proc") / std::to_string(pid) / "cmdline");
    const std::string argv0 = cmd.substr(0, cmd.find('\0'));
    if (fs::path(argv0).filename() == exe) return pid;
  }
  return 0;
}
}  // namespace

// (5) A consumer off the critical path stops for 8 s (SIGSTOP of the recorder): the loop
// runs ahead until the reliable KEEP_ALL histories towards it are full (a few hundred
// steps, 2-5 ms of wall time each here, so 8 s is always enough). The Reference and
// DisturbanceApplied writers, published W steps ahead, are refused first; they retry
// (lockstep streams are lossless) instead of dropping a step. Before they retried, the
// refused Reference(k) was lost and the MPC waited for it for ever (CI hang, 2026-12-13).
// When the recorder resumes, the run completes and still equals the in-process run.
TEST(LockstepSystem, FrozenRecorderSlowsTheRunButLosesNoStep) {
  const fs::path dir = freshDir("frozen");
  const std::string scenario = shortScenario(dir, 6.0);
  const fs::path out = dir / "run";
  const std::string run_id = "lockstep-test-frozen-" + std::to_string(getpid());
  const pid_t launcher = start({kLaunch, "run", "--scenario", scenario, "--out", out.string(),
                                "--mode-plan", "0:mpc", "--domain", std::to_string(uvms::testing::domain()), "--run-id", run_id,
                                "--timeout", "200"},
                               (dir / "launch.log").string());
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  // The plant matched every peer and is stepping, and a second more.
  while (slurp(out / "logs/plant.log").find("peers matched") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(50ms);
  std::this_thread::sleep_for(1s);
  const int recorder = processOfRun(run_id, "uvms-recorder");
  ASSERT_GT(recorder, 0) << slurp(dir / "launch.log");
  ASSERT_EQ(kill(recorder, SIGSTOP), 0);
  std::this_thread::sleep_for(8s);
  ASSERT_EQ(kill(recorder, SIGCONT), 0);
  ASSERT_EQ(waitExit(launcher, 260s), 0) << slurp(dir / "launch.log") << failureContext(out);
  expectCleanReport(readJson(out / "launch.json"));

  // The stall really reached the writers (else this test proved nothing): each lossless
  // writer logs its first retry once.
  int retried = 0;
  for (const auto& e : fs::directory_iterator(out / "logs"))
    if (slurp(e.path()).find("retrying (lockstep streams are lossless)") != std::string::npos)
      ++retried;
  EXPECT_GT(retried, 0) << "the 8 s stop never filled a writer's history\n" << failureContext(out);
  std::uint64_t failures = 0;
  for (const char* name : {"mpc", "fuzzy", "reference", "disturbance"})
    failures += readJson(out / "stats" / (std::string(name) + ".stats.json")).value("write_failures", std::uint64_t{0});
  failures += readJson(out / "stats" / "plant.stats.json").value("state_write_failures", std::uint64_t{0});
  EXPECT_EQ(failures, 0u);

  uvms::sim::Scenario s = uvms::config::loadScenarioFile(scenario);
  VectorSink inproc;
  uvms::sim::runInProcess(s, uvms::sim::ModePlan::constant(uvms::sim::Mode::kMpc), inproc);
  const auto rows = uvms::io::readCsv((out / "run.csv").string());
  ASSERT_EQ(rows.size(), 6000u);
  long mode_mismatches = 0;
  EXPECT_LE(maxAbsDiff(rows, inproc.rows, &mode_mismatches), 1e-9);
  EXPECT_EQ(mode_mismatches, 0);
}

// (6) --stall-timeout and --retries: a service that stops answering mid-run (SIGSTOP of
// mpc, standing in for the secured pairs Fast DDS 2.9.1 sometimes never connects,
// docs/security.md) stalls the loop; the launcher sees no new recorded step for 10 s (3 s
// was too short for a CI start-up: both attempts stalled before the first row), stops
// the attempt (exit 6 in its report), keeps its files in attempt-1/ and starts the whole
// run again. The second attempt completes and still equals the in-process run, which a
// lockstep run must, however many attempts it took.
TEST(LockstepSystem, StalledRunIsStoppedKeptAndStartedAgain) {
  const fs::path dir = freshDir("stalled");
  const std::string scenario = shortScenario(dir, 3.0);
  const fs::path out = dir / "run";
  const std::string run_id = "lockstep-test-stalled-" + std::to_string(getpid());
  const pid_t launcher = start({kLaunch, "run", "--scenario", scenario, "--out", out.string(),
                                "--mode-plan", "0:mpc,1:rmpf", "--domain", std::to_string(uvms::testing::domain()), "--run-id",
                                run_id, "--stall-timeout", "10", "--retries", "1", "--timeout",
                                "120"},
                               (dir / "launch.log").string());
  // Stop mpc once some rows are on disk (the recorder hands them over every 0.1 s), so
  // the stall is mid-run, not at start-up.
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  int mpc = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    mpc = processOfRun(run_id, "uvms-mpc");
    const std::string rows = slurp(out / "run.csv.tmp");
    if (mpc > 0 && std::count(rows.begin(), rows.end(), '\n') > 10) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_GT(mpc, 0) << slurp(dir / "launch.log");
  ASSERT_EQ(kill(mpc, SIGSTOP), 0);
  const auto stopped_at = std::chrono::steady_clock::now();
  ASSERT_EQ(waitExit(launcher, 200s), 0) << slurp(dir / "launch.log") << failureContext(out);
  EXPECT_GT(std::chrono::steady_clock::now() - stopped_at, 10s);

  const json first = readJson(out / "attempt-1" / "launch.json");
  EXPECT_EQ(first.value("exit_code", -1), 6) << first.dump(2);
  EXPECT_TRUE(first.value("stalled", false));
  EXPECT_NE(first.value("failure", std::string()).find("no new step recorded for 10 s"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(out / "attempt-1" / "logs" / "mpc.log"));
  const json report = readJson(out / "launch.json");
  ASSERT_EQ(report["attempts"].size(), 2u) << report.dump(2);
  EXPECT_EQ(report["attempts"][0]["exit_code"], 6);
  EXPECT_EQ(report["attempts"][1]["exit_code"], 0);
  EXPECT_EQ(report.value("exit_code", -1), 0);

  // The run's scenario copy carries the mode plan; compare's default tolerance is 1e-9.
  EXPECT_EQ(uvms::io::readCsv((out / "run.csv").string()).size(), 3000u);
  EXPECT_EQ(run({kLaunch, "compare", "--scenario", (out / "scenario.json").string(), "--csv",
                 (out / "run.csv").string(), "--out", (dir / "compare.json").string()},
                (dir / "compare.log").string(), 60s),
            0)
      << slurp(dir / "compare.log");
}

// A realtime attempt is a new experiment, not the same run: --retries refuses it before
// anything starts. --pace too: a realtime run keeps --rate-hz.
TEST(LockstepSystem, RetriesAndPaceAreRefusedForRealtime) {
  const fs::path dir = freshDir("retries_rt");
  const std::string scenario = shortScenario(dir, 1.0);
  const std::string log = (dir / "launch.log").string();
  EXPECT_EQ(run({kLaunch, "run", "--scenario", scenario, "--out", (dir / "run").string(),
                 "--clock", "realtime", "--retries", "1", "--domain", std::to_string(uvms::testing::domain())},
                log, 30s),
            2);
  EXPECT_NE(slurp(log).find("--retries: only for lockstep runs"), std::string::npos) << slurp(log);
  EXPECT_FALSE(fs::exists(dir / "run" / "logs"));
  const std::string pace_log = (dir / "pace.log").string();
  EXPECT_EQ(run({kLaunch, "run", "--scenario", scenario, "--out", (dir / "paced").string(),
                 "--clock", "realtime", "--pace", "1", "--domain", std::to_string(uvms::testing::domain())},
                pace_log, 30s),
            2);
  EXPECT_NE(slurp(pace_log).find("--pace: only for lockstep runs"), std::string::npos)
      << slurp(pace_log);
  EXPECT_FALSE(fs::exists(dir / "paced" / "logs"));
  // The plant on its own refuses it as well, before it joins the domain.
  const std::string plant_log = (dir / "plant.log").string();
  EXPECT_EQ(run({UVMS_PLANT, "--scenario", scenario, "--clock",
                 "realtime", "--pace", "1", "--out", (dir / "plant").string()},
                plant_log, 30s),
            2);
  EXPECT_NE(slurp(plant_log).find("--pace applies to --clock lockstep only"), std::string::npos)
      << slurp(plant_log);
}

// (7) --pace: a lockstep run no faster than R x real time, so an operator can act during
// it (the topology tests' uvmsctl calls need it). The loop takes at least its simulated
// time / R, and the recording is still the in-process run: only the publishing waits.
TEST(LockstepSystem, PacedRunLastsItsSimulatedTimeAndEqualsInProcess) {
  const fs::path dir = freshDir("paced");
  const std::string scenario = shortScenario(dir, 2.0);
  const fs::path out = dir / "run";
  ASSERT_EQ(run({kLaunch, "run", "--scenario", scenario, "--out", out.string(), "--mode-plan",
                 "0:mpc,1:rmpf", "--pace", "0.5", "--domain", std::to_string(uvms::testing::domain()), "--stall-timeout", "20",
                 "--timeout", "120"},
                (dir / "launch.log").string(), 200s),
            0)
      << slurp(dir / "launch.log") << failureContext(out);
  const json plant = readJson(out / "stats" / "plant.stats.json");
  EXPECT_EQ(plant.value("pace", 0.0), 0.5);
  // 2000 steps of 1 ms at half real time: state 2000 no earlier than 4 s after state 0
  // (unpaced, a quiet machine runs them in about 1.5 s). The plant paces on the monotonic
  // clock and stamps these in Unix time, read just after a publish: 0.05 s for the two.
  EXPECT_GE(plant.value("loop_end_unix_s", 0.0) - plant.value("loop_start_unix_s", 0.0), 3.95)
      << plant.dump(2);
  EXPECT_EQ(readJson(out / "launch.json").value("pace", 0.0), 0.5);
  EXPECT_NE(slurp(out / "logs" / "plant.log").find("paced at 0.5"), std::string::npos);
  EXPECT_EQ(uvms::io::readCsv((out / "run.csv").string()).size(), 2000u);
  EXPECT_EQ(run({kLaunch, "compare", "--scenario", (out / "scenario.json").string(), "--csv",
                 (out / "run.csv").string(), "--out", (dir / "compare.json").string()},
                (dir / "compare.log").string(), 60s),
            0)
      << slurp(dir / "compare.log");
}

// The launcher hands --pace on as it parsed it: std::to_string would have turned 1e-7 into
// "0.000000", an unpaced run. At 1e-7 a step takes 10^4 s, so the run ends on --timeout.
TEST(LockstepSystem, PaceReachesThePlantUnrounded) {
  const fs::path dir = freshDir("pace_exact");
  const std::string scenario = shortScenario(dir, 1.0);
  const fs::path out = dir / "run";
  EXPECT_EQ(run({kLaunch, "run", "--scenario", scenario, "--out", out.string(), "--pace",
                 "1e-7", "--domain", std::to_string(uvms::testing::domain()), "--timeout", "10"},
                (dir / "launch.log").string(), 120s),
            7)  // --timeout: the one exit-code table's 7
      << slurp(dir / "launch.log");
  EXPECT_NE(slurp(out / "logs" / "plant.log").find("paced at 1e-07 x real time"),
            std::string::npos)
      << slurp(out / "logs" / "plant.log");
}
