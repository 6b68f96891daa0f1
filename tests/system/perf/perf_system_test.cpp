// Pass/fail performance properties of the distributed loop, with the real executables
// (uvms-launch run).
//  (1) Allocation-free loops: every process of a lockstep run is started with the
//      alloc_counter LD_PRELOAD library; while the run is in its steady state (recording
//      rows 1000..3000 of 4000) the counting window is open (SIGUSR1 .. SIGUSR2). The main
//      thread of each of the six services, where its loop runs receive -> compute ->
//      publish, must allocate nothing outside Fast DDS (allocations with a libfastrtps /
//      libfastcdr frame, i.e. inside DataWriter::write, and the Fast DDS threads' are
//      printed, not asserted: they are the middleware's).
//  (2) Two vehicles in one domain (uvms-launch run --vehicles 2): each vehicle's recording
//      equals its in-process run to 1e-9 and carries its own vehicle id; so does each of
//      64 vehicles served by one set of processes.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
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
const std::string kCounter = UVMS_ALLOC_COUNTER;
const std::string kPaper = UVMS_PAPER_JSON;
const std::string kWork = UVMS_TEST_WORK_DIR;
const std::vector<std::string> kServices = {"supervisor", "reference", "disturbance",
                                            "fuzzy",      "mpc",       "plant"};

fs::path freshDir(const std::string& name) {
  const fs::path p = fs::path(kWork) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string shortScenario(const fs::path& dir, double duration) {
  std::ifstream in(kPaper);
  json j = json::parse(in);
  j["duration"] = duration;
  j["link_switch_time"] = duration / 2;  // metric windows inside the run
  j["pitch_window"] = duration / 2;
  const fs::path out = dir / "scenario.json";
  std::ofstream(out) << j.dump(2);
  return out.string();
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json readJson(const fs::path& p) { return json::parse(slurp(p)); }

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

/// Exit code, -sig if killed, -1000 on timeout (then SIGKILLed), -1 if still running
/// and poll is set.
int waitExit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    std::this_thread::sleep_for(20ms);
  }
  kill(pid, SIGTERM);
  std::this_thread::sleep_for(5s);
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1000;
}

/// Live processes whose environment carries UVMS_RUN_ID=<run_id>: pid -> comm.
std::map<int, std::string> processesOfRun(const std::string& run_id) {
  std::map<int, std::string> out;
  const std::string needle = "UVMS_RUN_ID=" + run_id;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::isdigit(static_cast<unsigned char>(name[0]))) continue;
    const std::string env = slurp(e.path() / "environ");
    std::size_t pos = 0;
    while (pos < env.size()) {
      const std::size_t end = env.find('\0', pos);
      if (env.compare(pos, (end == std::string::npos ? env.size() : end) - pos, needle) == 0) {
        std::string comm = slurp(e.path() / "comm");
        comm.erase(std::remove(comm.begin(), comm.end(), '\n'), comm.end());
        out[std::stoi(name)] = comm;
        break;
      }
      if (end == std::string::npos) break;
      pos = end + 1;
    }
  }
  return out;
}

long countLines(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return 0;
  long n = 0;
  char buf[1 << 16];
  while (in.read(buf, sizeof(buf)) || in.gcount() > 0) {
    n += std::count(buf, buf + in.gcount(), '\n');
    if (!in) break;
  }
  return n;
}

class VectorSink final : public uvms::sim::SampleSink {
 public:
  void consume(const uvms::sim::Sample& s) override { rows.push_back(s); }
  std::vector<uvms::sim::Sample> rows;
};

double maxAbsDiff(const std::vector<uvms::sim::Sample>& a, const std::vector<uvms::sim::Sample>& b) {
  if (a.size() != b.size()) return INFINITY;
  double m = 0.0;
  auto upd = [&](double x, double y) {
    const double d = x == y ? 0.0 : std::fabs(x - y);
    m = std::max(m, std::isnan(d) ? INFINITY : d);
  };
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].step != b[k].step || a[k].mode != b[k].mode) return INFINITY;
    upd(a[k].weight, b[k].weight);
    for (int i = 0; i < 4; ++i) {
      upd(a[k].q(i), b[k].q(i));
      upd(a[k].qd(i), b[k].qd(i));
      upd(a[k].q_d(i), b[k].q_d(i));
      upd(a[k].tau(i), b[k].tau(i));
      upd(a[k].tau_mpc(i), b[k].tau_mpc(i));
      upd(a[k].delta_est(i), b[k].delta_est(i));
      upd(a[k].u_fuzzy(i), b[k].u_fuzzy(i));
      upd(a[k].disturbance(i), b[k].disturbance(i));
    }
  }
  return m;
}

/// The service a report belongs to ("" for the launcher, the recorder or a child shell):
/// comm is the executable name cut to 15 characters ("uvms-disturbanc").
std::string serviceOf(const std::string& comm) {
  for (const auto& s : kServices)
    if (("uvms-" + s).substr(0, 15) == comm) return s;
  return "";
}

}  // namespace

TEST(PerfSystem, ServiceLoopsAllocateNothingOnceRunning) {
  const fs::path dir = freshDir("alloc");
  const std::string scenario = shortScenario(dir, 4.0);
  const fs::path out = dir / "run";
  const fs::path reports = dir / "alloc";
  fs::create_directories(reports);
  const std::string run_id = "perf-alloc-" + std::to_string(getpid());
  const pid_t launcher =
      start({kLaunch, "run", "--scenario", scenario, "--out", out.string(), "--mode-plan",
             "0:mpc,2:rmpf", "--domain", std::to_string(uvms::testing::domain()), "--run-id", run_id, "--timeout", "150"},
            (dir / "launch.log").string(),
            {"LD_PRELOAD=" + kCounter, "UVMS_ALLOC_REPORT_DIR=" + reports.string()});
  // Rows 1000..3000+ of 4000: past start-up and discovery, before the final state; the
  // mode switch at 2 s (step 2000, blend included) lies inside.
  const fs::path csv_tmp = out / "run.csv.tmp";
  long armed_at = -1, disarmed_at = -1;
  std::map<int, std::string> procs;
  const auto deadline = std::chrono::steady_clock::now() + 150s;
  int status = 0;
  bool exited = false;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(launcher, &status, WNOHANG) == launcher) {
      exited = true;
      break;
    }
    const long rows = countLines(csv_tmp) - 1;  // header
    if (armed_at < 0 && rows >= 1000) {
      procs = processesOfRun(run_id);
      for (const auto& [pid, comm] : procs) kill(pid, SIGUSR1);
      armed_at = rows;
    } else if (armed_at >= 0 && disarmed_at < 0 && rows >= std::max(3000L, armed_at + 1500)) {
      // (The recorder hands rows over every 0.1 s, ~200 rows here; the first count seen
      // past 1000 can be well past it: ci, 2026-12-15, armed at 1720 with 0.5 s.)
      for (const auto& [pid, comm] : procs) kill(pid, SIGUSR2);
      disarmed_at = countLines(csv_tmp) - 1;
    }
    std::this_thread::sleep_for(50ms);
  }
  if (!exited) {
    kill(launcher, SIGTERM);
    waitpid(launcher, &status, 0);
  }
  ASSERT_TRUE(exited) << "the run did not end in 150 s\n" << slurp(dir / "launch.log");
  // Exit 5 (Fast DDS SHM files left in /dev/shm) is accepted here: the launcher cannot tell
  // its own files from those of other suites running at the same time (seen: another
  // domain's sem.fastrtps_port*_mutex); the lockstep suite checks leftovers on its own.
  ASSERT_TRUE(WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 5))
      << slurp(dir / "launch.log");
  ASSERT_GE(armed_at, 1000) << "window never opened";
  ASSERT_GE(disarmed_at, 3000) << "window never closed";
  // The window spanned at least 1500 steps of every service (rows are written after the
  // step's command, so recorder rows lag the services by a few steps at most).
  EXPECT_GE(disarmed_at - armed_at, 1500);

  std::map<std::string, json> by_service;
  for (const auto& e : fs::directory_iterator(reports)) {
    if (e.path().extension() != ".json") continue;
    const json r = readJson(e.path());
    const std::string s = serviceOf(r.at("process").get<std::string>());
    if (!s.empty()) by_service[s] = r;
  }
  for (const auto& s : kServices) {
    SCOPED_TRACE(s);
    ASSERT_TRUE(by_service.count(s)) << "no allocation report from uvms-" << s;
    const json& r = by_service[s];
    EXPECT_EQ(r.at("armed").get<int>(), 1);
    EXPECT_EQ(r.at("disarmed").get<int>(), 1);
    // The steps run where the samples arrive (the participant's receive threads) and the
    // loop thread does the timed work: the product's own code allocates nothing on any
    // thread. What Fast DDS allocates (its write and receive paths) is reported.
    std::uint64_t other = 0;
    for (const auto& t : r.at("threads")) {
      EXPECT_EQ(t.at("product_allocations").get<std::uint64_t>(), 0u)
          << "uvms-" << s << " thread '" << t.at("name").get<std::string>() << "' allocated "
          << t.at("product_allocations") << " times outside Fast DDS during steps " << armed_at << ".."
          << disarmed_at << "; first stacks: " << t.at("stacks").dump(1);
      other += t.at("dds_allocations").get<std::uint64_t>();
      if (t.at("allocations").get<std::uint64_t>() > 0)
        std::printf("[ info ] uvms-%s thread '%s': %llu allocations (%llu inside Fast DDS) in the window (%ld "
                    "recorded steps)\n",
                    s.c_str(), t.at("name").get<std::string>().c_str(),
                    static_cast<unsigned long long>(t.at("allocations").get<std::uint64_t>()),
                    static_cast<unsigned long long>(t.at("dds_allocations").get<std::uint64_t>()),
                    disarmed_at - armed_at);
    }
    RecordProperty("dds_allocations_" + s, std::to_string(other));
  }
}

// Each vehicle's streams live in its own partition: with both vehicles in one partition,
// 2 of 4 runs stalled (one sample of a RELIABLE KEEP_ALL stream never reached one reader
// and was never repaired) while every reader matched the writers of both vehicles.
TEST(PerfSystem, TwoVehiclesInOneDomainEachEqualTheirInProcessRun) {
  const fs::path dir = freshDir("vehicles2");
  const std::string scenario = shortScenario(dir, 2.0);
  const fs::path out = dir / "run";
  const pid_t launcher = start({kLaunch, "run", "--scenario", scenario, "--out", out.string(),
                                "--vehicles", "2", "--vehicle-id", "3", "--hosting", "per-vehicle",
                                "--mode-plan", "0:rmpf", "--domain", std::to_string(uvms::testing::domain()), "--timeout", "150"},
                               (dir / "launch.log").string());
  const int code = waitExit(launcher, 200s);
  ASSERT_EQ(code, 0) << slurp(dir / "launch.log");
  const json report = readJson(out / "launch.json");
  ASSERT_EQ(report.at("vehicles").get<int>(), 2);
  ASSERT_EQ(report.at("runs").size(), 2u);

  uvms::sim::Scenario s = uvms::config::loadScenarioFile(scenario);
  VectorSink inproc;
  uvms::sim::runInProcess(s, uvms::sim::ModePlan::constant(uvms::sim::Mode::kRmpf), inproc);
  for (const std::uint32_t id : {3u, 4u}) {
    SCOPED_TRACE("vehicle " + std::to_string(id));
    const fs::path v = out / ("vehicle-" + std::to_string(id));
    const json l = readJson(v / "launch.json");
    EXPECT_EQ(l.at("exit_code").get<int>(), 0);
    EXPECT_EQ(l.at("domain").get<int>(), uvms::testing::domain());
    const json plant = readJson(v / "stats" / "plant.stats.json");
    EXPECT_EQ(plant.at("vehicle_id").get<std::uint32_t>(), id);
    // Each vehicle's streams are in its own partition: the other vehicle's commands and
    // disturbances never reach this plant (with one shared partition: one of each per step).
    EXPECT_EQ(plant.at("foreign_vehicle").get<std::uint64_t>(), 0u);
    const auto rows = uvms::io::readCsv((v / "run.csv").string());
    ASSERT_EQ(rows.size(), 2000u);
    EXPECT_LE(maxAbsDiff(rows, inproc.rows), 1e-9);
  }
}

// Shared hosting (docs/performance.md, "Several vehicles in one domain"): three vehicles,
// at most two per process, so one group is a shared run (seven processes serving vehicles
// 3 and 4, a thread per vehicle) and one an ordinary run (vehicle 5). Every vehicle's
// recording equals its in-process run, and each shared process served both its vehicles.
TEST(PerfSystem, SharedHostingEachVehicleEqualsItsInProcessRun) {
  const fs::path dir = freshDir("shared3");
  const std::string scenario = shortScenario(dir, 2.0);
  const fs::path out = dir / "run";
  const pid_t launcher = start({kLaunch, "run", "--scenario", scenario, "--out", out.string(),
                                "--vehicles", "3", "--vehicle-id", "3", "--hosting", "shared",
                                "--vehicles-per-process", "2", "--mode-plan", "0:rmpf",
                                "--domain", std::to_string(uvms::testing::domain()), "--timeout", "150"},
                               (dir / "launch.log").string());
  const int code = waitExit(launcher, 200s);
  ASSERT_EQ(code, 0) << slurp(dir / "launch.log");
  const json report = readJson(out / "launch.json");
  EXPECT_EQ(report.at("hosting").get<std::string>(), "shared");
  EXPECT_EQ(report.at("vehicles_per_process").get<int>(), 2);
  ASSERT_EQ(report.at("runs").size(), 2u);

  const fs::path group = out / "vehicles-3-4";
  const json shared = readJson(group / "launch.json");
  EXPECT_EQ(shared.at("hosting").get<std::string>(), "shared");
  EXPECT_EQ(shared.at("vehicles").get<int>(), 2);
  EXPECT_EQ(shared.at("processes").size(), 7u);  // one set for both vehicles
  for (const auto& s : kServices) {
    // Each line of a vehicle's thread carries its tag after the service name.
    const std::string log = slurp(group / "logs" / (s + ".log"));
    for (const char* tag : {" v3] ", " v4] "})
      EXPECT_NE(log.find("[" + s + tag), std::string::npos) << s << " lacks" << tag << "\n" << log;
  }

  uvms::sim::Scenario sc = uvms::config::loadScenarioFile(scenario);
  VectorSink inproc;
  uvms::sim::runInProcess(sc, uvms::sim::ModePlan::constant(uvms::sim::Mode::kRmpf), inproc);
  for (const std::uint32_t id : {3u, 4u, 5u}) {
    SCOPED_TRACE("vehicle " + std::to_string(id));
    const fs::path v = id == 5 ? out / "vehicle-5" : group / ("vehicle-" + std::to_string(id));
    const json plant = readJson(v / "stats" / "plant.stats.json");
    EXPECT_EQ(plant.at("vehicle_id").get<std::uint32_t>(), id);
    EXPECT_EQ(plant.at("foreign_vehicle").get<std::uint64_t>(), 0u);
    const json rec = readJson(v / "stats" / "recorder.stats.json");
    EXPECT_EQ(rec.at("vehicle_id").get<std::uint32_t>(), id);
    const auto rows = uvms::io::readCsv((v / "run.csv").string());
    ASSERT_EQ(rows.size(), 2000u);
    EXPECT_LE(maxAbsDiff(rows, inproc.rows), 1e-9);
  }
}

// --vehicles N > 1 needs a per-vehicle --out (and the recorder's --csv); the launcher's
// --vehicles-per-process needs --hosting shared. Exit 2, one line naming the option.
// A fleet in one set of processes (docs/performance.md): 64 vehicles, each service one
// process serving all of them. The recorder, the reader of every stream, trails the loop
// by up to a flow-control window; the writers wait at the end until it has everything
// (runtime::detail::flushAllowanceS), so every recording is whole and equals its vehicle's
// in-process run.
TEST(PerfSystem, SixtyFourVehiclesInOneSetOfProcessesEachEqualTheirInProcessRun) {
  const fs::path dir = freshDir("fleet64");
  constexpr std::uint32_t kFirst = 1, kCount = 64;
  const std::string scenario = shortScenario(dir, 0.5);
  const fs::path out = dir / "run";
  const pid_t launcher = start({kLaunch, "run", "--scenario", scenario, "--out", out.string(),
                                "--vehicles", std::to_string(kCount), "--vehicle-id", std::to_string(kFirst),
                                "--mode-plan", "0:rmpf", "--grace", "20",
                                "--domain", std::to_string(uvms::testing::domain()), "--timeout", "300"},
                               (dir / "launch.log").string());
  const int code = waitExit(launcher, 360s);
  ASSERT_EQ(code, 0) << slurp(dir / "launch.log");
  const json report = readJson(out / "launch.json");
  EXPECT_EQ(report.at("hosting").get<std::string>(), "shared");
  EXPECT_EQ(report.at("processes").size(), 7u);

  uvms::sim::Scenario sc = uvms::config::loadScenarioFile(scenario);
  VectorSink inproc;
  uvms::sim::runInProcess(sc, uvms::sim::ModePlan::constant(uvms::sim::Mode::kRmpf), inproc);
  for (std::uint32_t id = kFirst; id < kFirst + kCount; ++id) {
    SCOPED_TRACE("vehicle " + std::to_string(id));
    const fs::path v = out / ("vehicle-" + std::to_string(id));
    const json rec = readJson(v / "stats" / "recorder.stats.json");
    EXPECT_TRUE(rec.at("complete").get<bool>());
    EXPECT_EQ(rec.at("incomplete_rows").get<std::uint64_t>(), 0u);
    const auto rows = uvms::io::readCsv((v / "run.csv").string());
    ASSERT_EQ(rows.size(), inproc.rows.size());
    EXPECT_LE(maxAbsDiff(rows, inproc.rows), 1e-9);
  }
}

TEST(PerfSystem, SharedHostingBadArgumentsExitTwoNamingTheOption) {
  const fs::path dir = freshDir("shared_bad");
  const std::string scenario = shortScenario(dir, 0.1);
  const std::string bin = fs::path(kLaunch).parent_path().string();
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{bin + "/uvms-mpc", "--scenario", scenario, "--vehicles", "2", "--out", dir.string()},
       "--out: must contain {id}"},
      {{bin + "/uvms-plant", "--scenario", scenario, "--vehicles", "0"}, "--vehicles: must be a whole number 1..256"},
      {{bin + "/uvms-supervisor", "--scenario", scenario, "--vehicles", "300", "--out", "x-{id}"},
       "--vehicles: must be a whole number 1..256"},
      {{bin + "/uvms-recorder", "--scenario", scenario, "--vehicles", "2", "--out", "s-{id}",
        "--csv", (dir / "run.csv").string()},
       "--csv: must contain {id}"},
      {{kLaunch, "run", "--scenario", scenario, "--out", (dir / "r").string(), "--vehicles", "2",
        "--hosting", "per-vehicle", "--vehicles-per-process", "1"},
       "--vehicles-per-process: only with --hosting shared"},
      {{kLaunch, "run", "--scenario", scenario, "--out", (dir / "r").string(), "--hosting", "all"},
       "--hosting"}};
  int i = 0;
  for (const auto& c : cases) {
    const std::string log = (dir / ("bad" + std::to_string(i++) + ".log")).string();
    const int code = waitExit(start(c.args, log), 20s);
    const std::string text = slurp(log);
    EXPECT_EQ(code, 2) << c.args[0] << "\n" << text;
    EXPECT_NE(text.find(c.says), std::string::npos) << c.args[0] << "\n" << text;
    EXPECT_LE(std::count(text.begin(), text.end(), '\n'), 1) << text;
  }
  EXPECT_FALSE(fs::exists(dir / "r" / "launch.json"));  // nothing ran
}
