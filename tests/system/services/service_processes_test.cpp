// Smoke tests of uvms-plant, uvms-reference and uvms-disturbance as real processes: a short
// lockstep run with a test command peer reaches its end (every service exits 0, the plant
// integrated every step once despite duplicate and stale commands), requests are answered
// (invalid ones rejected with a reason), and start-up errors give the documented exit codes.
// Every child is bounded in time; each test uses its own DDS domain.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <uvms/testing/domains.hpp>

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

/// A child process with stdout and stderr captured through one pipe.
class Child {
 public:
  Child(const std::string& exe, const std::vector<std::string>& args) {
    int fds[2];
    if (pipe(fds) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<std::string> argv_s = {exe};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    fd_ = fds[0];
    fcntl(fd_, F_SETFL, O_NONBLOCK);
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (fd_ >= 0) close(fd_);
  }
  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  void signal(int sig) const { kill(pid_, sig); }
  /// Exit code, or -1 after killing the child at timeout.
  int waitExit(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    int status = 0;
    for (;;) {
      drain();
      if (waitpid(pid_, &status, WNOHANG) == pid_) break;
      if (Clock::now() >= deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        reaped_ = true;
        drain();
        return -1;
      }
      std::this_thread::sleep_for(20ms);
    }
    reaped_ = true;
    drain();
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  const std::string& output() const { return out_; }

 private:
  void drain() {
    char buf[4096];
    for (;;) {
      const ssize_t n = read(fd_, buf, sizeof buf);
      if (n <= 0) break;
      out_.append(buf, static_cast<std::size_t>(n));
    }
  }
  pid_t pid_ = -1;
  int fd_ = -1;
  bool reaped_ = false;
  std::string out_;
};

// Slots of this test process's domain block (tests/support); the index keeps runs apart.
std::string domainFor(int index) { return std::to_string(uvms::testing::domain(index)); }

/// A fresh folder with a short scenario (duration s at dt 1 ms, one sine disturbance).
struct Workdir {
  fs::path dir;
  fs::path scenario;
  fs::path qos;
  explicit Workdir(const std::string& tag, double duration) {
    dir = fs::temp_directory_path() / ("uvms_service_processes_" + tag + "_" + std::to_string(getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    scenario = dir / "scenario.json";
    const nlohmann::json j = {
        {"name", "service_processes_smoke"},
        {"duration", duration},
        {"dt", 0.001},
        {"reference",
         {{"x", {{"kind", "sine"}, {"amplitude", 0.5}, {"omega", 1.0}}},
          {"z", {{"kind", "constant"}}},
          {"pitch", {{"kind", "constant"}}},
          {"link", {{"kind", "constant"}}}}},
        {"disturbances",
         {{{"id", "x_sine"}, {"axis", "x"}, {"shape", "sine"}, {"amplitude", 2.0},
           {"frequency", 1.0}}}}};
    std::ofstream(scenario) << j.dump(2);
    qos = fs::path(UVMS_QOS_DIR) / "shm_udp.xml";  // endpoints.xml comes from its folder
  }
  ~Workdir() { fs::remove_all(dir); }
  nlohmann::json stats(const std::string& service) const {
    std::ifstream in(dir / (service + ".stats.json"));
    if (!in) return nullptr;
    return nlohmann::json::parse(in);
  }
};

std::vector<std::string> common(const Workdir& w, const std::string& domain) {
  return {"--scenario", w.scenario.string(), "--domain", domain, "--qos", w.qos.string(),
          "--out", w.dir.string(),
          "--log-level", "info", "--run-id", "smoke"};
}

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

TEST(ServiceProcesses, LockstepRunReachesTheEndAndAnswersRequests) {
  const Workdir w("lockstep", 0.5);
  const std::string domain = domainFor(0);
  const auto args = common(w, domain);
  Child disturbance(UVMS_DISTURBANCE_EXE, args);
  Child reference(UVMS_REFERENCE_EXE, args);
  // 2 ms per answer: the run lasts > 1 s, long enough for the requests to land mid-run.
  Child peer(UVMS_PEER_EXE, {"command", "--qos", w.qos.string(), "--domain", domain, "--steps", "500", "--delay-us",
                             "2000", "--duplicate"});
  Child plant(UVMS_PLANT_EXE, plus(args, {"--ready-timeout", "15"}));
  Child requester(UVMS_PEER_EXE, {"request", "--qos", w.qos.string(), "--domain", domain});
  ASSERT_TRUE(disturbance.started() && reference.started() && peer.started() &&
              plant.started() && requester.started());

  EXPECT_EQ(requester.waitExit(15s), 0) << requester.output();
  EXPECT_EQ(plant.waitExit(18s), 0) << plant.output();
  EXPECT_EQ(peer.waitExit(3s), 0) << peer.output();
  EXPECT_EQ(disturbance.waitExit(3s), 0) << disturbance.output();
  EXPECT_EQ(reference.waitExit(3s), 0) << reference.output();

  const std::string& acks = requester.output();
  EXPECT_NE(acks.find("ACK id=101 service=disturbance accepted=0 assigned=0 reason=axis:"),
            std::string::npos) << acks;
  EXPECT_NE(acks.find("ACK id=102 service=disturbance accepted=0 assigned=0 reason=amplitude:"),
            std::string::npos) << acks;
  EXPECT_NE(acks.find("ACK id=103 service=disturbance accepted=1 assigned=2 reason=added id 2"),
            std::string::npos) << acks;
  EXPECT_NE(acks.find("ACK id=104 service=disturbance accepted=0 assigned=0 reason=disturbance_id:"),
            std::string::npos) << acks;

  const nlohmann::json ps = w.stats("plant");
  ASSERT_TRUE(ps.is_object()) << plant.output();
  EXPECT_EQ(ps.at("steps"), 500);
  EXPECT_EQ(ps.at("completed"), true);
  EXPECT_EQ(ps.at("run_id"), "smoke");
  // Every command was sent twice and a stale repeat went out every 100 steps: each extra
  // copy is ignored, as a duplicate (step still in hand) or as stale (step already done).
  EXPECT_GE(ps.at("duplicates").get<int>() + ps.at("stale").get<int>(), 500 + 4);
  EXPECT_EQ(ps.at("latency_state_to_command").at("count"), 500);
  EXPECT_GT(ps.at("latency_state_to_command").at("p50_us").get<double>(), 0.0);
  for (const auto& v : ps.at("final_state").at("q")) EXPECT_TRUE(std::isfinite(v.get<double>()));

  const nlohmann::json ds = w.stats("disturbance");
  ASSERT_TRUE(ds.is_object());
  EXPECT_EQ(ds.at("requests_accepted"), 1);
  EXPECT_EQ(ds.at("requests_rejected"), 3);
  EXPECT_EQ(ds.at("completed"), true);
  EXPECT_EQ(ds.at("next_step"), 500);  // steps 0..N-1, each once (plus start-up repeats)
  const nlohmann::json rs = w.stats("reference");
  ASSERT_TRUE(rs.is_object());
  EXPECT_EQ(rs.at("completed"), true);
  EXPECT_EQ(rs.at("next_step"), 500);
}

TEST(ServiceProcesses, RealtimePlantKeepsItsRateAndCountsCommands) {
  const Workdir w("realtime", 0.3);
  const std::string domain = domainFor(1);
  const auto args = plus(common(w, domain), {"--clock", "realtime", "--rate-hz", "500"});
  Child disturbance(UVMS_DISTURBANCE_EXE, args);
  Child peer(UVMS_PEER_EXE, {"command", "--qos", w.qos.string(), "--domain", domain, "--steps", "300"});
  Child plant(UVMS_PLANT_EXE, plus(args, {"--ready-timeout", "15"}));
  ASSERT_TRUE(disturbance.started() && peer.started() && plant.started());
  EXPECT_EQ(plant.waitExit(18s), 0) << plant.output();
  EXPECT_EQ(peer.waitExit(3s), 0) << peer.output();
  EXPECT_EQ(disturbance.waitExit(3s), 0) << disturbance.output();
  const nlohmann::json ps = w.stats("plant");
  ASSERT_TRUE(ps.is_object()) << plant.output();
  EXPECT_EQ(ps.at("steps"), 300);
  EXPECT_EQ(ps.at("completed"), true);
  // Every step is either answered on time or counted missing; both counters are consistent.
  EXPECT_LE(ps.at("missing").get<int>(), 300);
  EXPECT_GT(ps.at("commands_received").get<int>(), 0);
  EXPECT_EQ(ps.at("period_jitter").at("count"), 300);
  EXPECT_EQ(ps.at("rate_hz"), 500.0);
}

// Fast DDS 2.9.1 hangs deleting a writer whose history its readers have not acknowledged
// when the periodic heartbeat fires mid-release (docs/reliability.md): 8 of 8 such deletions
// hung before the runtime's workaround.
TEST(ServiceProcesses, DeletingAWriterItsReaderHasNotAcknowledgedEnds) {
  const Workdir w("teardown", 0.1);
  // The plant's command reader: matched while the plant waits for its peers, then stopped.
  Child plant(UVMS_PLANT_EXE, plus(common(w, domainFor(3)), {"--ready-timeout", "30"}));
  ASSERT_TRUE(plant.started());
  Child peer(UVMS_PEER_EXE, {"teardown", "--qos", w.qos.string(), "--domain", domainFor(3), "--stop-pid",
                             std::to_string(plant.pid())});
  ASSERT_TRUE(peer.started());
  EXPECT_EQ(peer.waitExit(20s), 0) << peer.output();
  EXPECT_NE(peer.output().find("WROTE 16384"), std::string::npos) << peer.output();
  EXPECT_NE(peer.output().find("DELETED IN"), std::string::npos) << peer.output();
  plant.signal(SIGCONT);
}

TEST(ServiceProcesses, PlantWithoutPeersFailsNamingThem) {
  const Workdir w("nopeers", 0.1);
  Child plant(UVMS_PLANT_EXE, plus(common(w, domainFor(2)), {"--ready-timeout", "1"}));
  ASSERT_TRUE(plant.started());
  EXPECT_EQ(plant.waitExit(10s), 3) << plant.output();  // exit 3: peers missing (no answer)
  EXPECT_NE(plant.output().find("uvms-mpc"), std::string::npos) << plant.output();
  EXPECT_NE(plant.output().find("uvms-disturbance"), std::string::npos) << plant.output();
}

TEST(ServiceProcesses, BadArgumentsExitTwoWithOneLine) {
  const Workdir w("badargs", 0.1);
  for (const char* exe : {UVMS_PLANT_EXE, UVMS_REFERENCE_EXE, UVMS_DISTURBANCE_EXE}) {
    Child bad_clock(exe, {"--scenario", w.scenario.string(), "--clock", "sometimes"});
    EXPECT_EQ(bad_clock.waitExit(5s), 2) << bad_clock.output();
    EXPECT_NE(bad_clock.output().find("--clock"), std::string::npos) << bad_clock.output();
    Child no_file(exe, {"--scenario", (w.dir / "missing.json").string()});
    EXPECT_EQ(no_file.waitExit(5s), 2) << no_file.output();
    EXPECT_NE(no_file.output().find("missing.json"), std::string::npos) << no_file.output();
    Child bad_level(exe, {"--scenario", w.scenario.string(), "--log-level", "loud"});
    EXPECT_EQ(bad_level.waitExit(5s), 2) << bad_level.output();
  }
  for (const char* wait : {"soon", "-1", "nan"}) {
    Child bad_wait(UVMS_MPC_EXE, {"--scenario", w.scenario.string(), "--comp-wait-us", wait});
    EXPECT_EQ(bad_wait.waitExit(5s), 2) << bad_wait.output();
    EXPECT_NE(bad_wait.output().find("--comp-wait-us: must be auto or a decimal number"), std::string::npos)
        << bad_wait.output();
  }
}

// Lockstep: a follower subscribes to PlantState only once it holds Reference(0). The plant
// starts when its state readers matched, and a reference writer keeps only a history's
// worth of acknowledged samples: a compensator that matched the reference late (seen with
// a secured discovery) waited for Reference(0) for ever while the loop ran on in plain MPC.
TEST(ServiceProcesses, LockstepFollowerSubscribesToTheClockOnlyWithReferenceZero) {
  const Workdir w("start-inputs", 0.5);
  const std::string domain = domainFor(3);
  Child states(UVMS_PEER_EXE, {"state-readers", "--qos", w.qos.string(), "--domain", domain, "--seconds", "12"});
  Child fuzzy(UVMS_FUZZY_EXE, common(w, domain));
  ASSERT_TRUE(states.started() && fuzzy.started());
  // Discovery between two local participants takes well under a second: a fuzzy that
  // subscribed at once would be matched long before the reference exists.
  std::this_thread::sleep_for(4s);
  Child reference(UVMS_REFERENCE_EXE, common(w, domain));
  ASSERT_TRUE(reference.started());
  EXPECT_EQ(states.waitExit(20s), 0) << states.output();
  fuzzy.signal(SIGTERM);
  reference.signal(SIGTERM);
  EXPECT_EQ(fuzzy.waitExit(5s), 0) << fuzzy.output();
  EXPECT_EQ(reference.waitExit(5s), 0) << reference.output();
  // READERS n AT t: none before the reference started (t < 4 s), both after it did.
  std::istringstream lines(states.output());
  std::string word;
  int readers = 0;
  double at = 0.0;
  double first_at = -1.0;
  int most = 0;
  while (lines >> word) {
    if (word != "READERS" || !(lines >> readers >> word >> at)) continue;
    if (readers > 0 && first_at < 0) first_at = at;
    most = std::max(most, readers);
  }
  EXPECT_GE(first_at, 3.5) << states.output();
  EXPECT_EQ(most, 1) << states.output();  // the fuzzy's (the reference follows uvms/plant/progress)
  EXPECT_NE(fuzzy.output().find("step 0 of Reference held"), std::string::npos) << fuzzy.output();
}

// SIGINT, SIGTERM and SIGHUP (a closed terminal) each stop a service with exit 0, so it
// releases its entities and shared memory instead of dying by the signal's default action.
TEST(ServiceProcesses, StopSignalsStopAWaitingServiceCleanly) {
  for (const int sig : {SIGTERM, SIGINT, SIGHUP}) {
    const Workdir w("stop-signal-" + std::to_string(sig), 0.1);
    Child reference(UVMS_REFERENCE_EXE, common(w, domainFor(2)));
    ASSERT_TRUE(reference.started());
    std::this_thread::sleep_for(1500ms);
    reference.signal(sig);
    EXPECT_EQ(reference.waitExit(3s), 0) << strsignal(sig) << "\n" << reference.output();
  }
}
