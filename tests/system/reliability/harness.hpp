#pragma once
// Reliability system tests: the real service executables as child processes (each killable
// on its own, unlike under uvms-launch, which stops the whole run when one dies) and an
// in-process observer that records every PlantState, Reference and ActuatorCommand.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/conversions/conversions.hpp>
#include <uvms/runtime/signals.hpp>
#include <uvms/runtime/endpoints.hpp>

namespace uvms::reliability_test {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

inline std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

/// Appends every thread's stack of a live process to log (gdb, if installed): a service
/// that outlives its SIGTERM by the test's bound shows where it hangs (slow DDS teardown,
/// docs/reliability.md). Bounded to 30 s; a no-op without /usr/bin/gdb.
inline void dumpStacks(pid_t pid, const std::string& log) {
  if (access("/usr/bin/gdb", X_OK) != 0) return;
  {
    std::ofstream out(log, std::ios::app);
    out << "\n==== test harness: pid " << pid << " did not exit in time; its stacks (gdb):\n";
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<std::string> argv_s = {"/usr/bin/gdb", "-p", std::to_string(pid), "-batch",
                                     "-ex", "thread apply all bt 30"};
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t gdb = -1;
  if (posix_spawn(&gdb, argv_s[0].c_str(), &actions, nullptr, argv.data(), environ) == 0) {
    const auto end = Clock::now() + std::chrono::seconds(30);
    while (waitpid(gdb, nullptr, WNOHANG) != gdb) {
      if (Clock::now() >= end) {
        kill(gdb, SIGKILL);
        waitpid(gdb, nullptr, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  posix_spawn_file_actions_destroy(&actions);
}

/// A child process, stdout and stderr appended to log.
class Child {
 public:
  Child(const std::string& exe, const std::vector<std::string>& args, const std::string& log)
      : log_(log) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    std::vector<std::string> argv_s = {exe};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  bool started() const { return pid_ > 0; }
  void signal(int sig) const {
    if (pid_ > 0 && !reaped_) kill(pid_, sig);
  }
  /// SIGKILL and reap (the crash under test).
  void crash() {
    signal(SIGKILL);
    if (pid_ > 0 && !reaped_) waitpid(pid_, nullptr, 0);
    reaped_ = true;
  }
  /// Exit code; -1 after a SIGKILL at timeout; 128+N when killed by signal N.
  int waitExit(std::chrono::milliseconds timeout) {
    if (reaped_) return code_;
    const auto deadline = Clock::now() + timeout;
    int status = 0;
    for (;;) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) break;
      if (Clock::now() >= deadline) {
        dumpStacks(pid_, log_);
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        reaped_ = true;
        code_ = -1;
        return code_;
      }
      std::this_thread::sleep_for(20ms);
    }
    reaped_ = true;
    code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return code_;
  }

 private:
  std::string log_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int code_ = -1;
};

inline bool finite4(const std::array<double, 4>& a) {
  for (double v : a)
    if (!std::isfinite(v)) return false;
  return true;
}

/// A test's own participant watching the run on `domain` (qos: a QoS file list, "" for the default).
inline std::unique_ptr<runtime::Participant> watchParticipant(std::uint32_t domain, const char* name,
                                                              const std::string& qos = "") {
  runtime::ParticipantOptions o;
  o.domain_id = domain;
  if (!qos.empty()) o.qos = runtime::splitQosList(qos, "qos");
  o.name = name;
  return std::make_unique<runtime::Participant>(o);
}

/// Records the loop's streams of one vehicle from its own participant (a thread pops the
/// FIFOs all the time, so it never throttles the reliable writers).
class Observer {
 public:
  struct StateRow {
    std::uint64_t step = 0;
    std::int64_t arrival_ns = 0;
    std::array<double, 4> q{};
  };

  Observer(std::uint32_t domain, std::uint32_t vehicle, const std::string& qos = "")
      : vehicle_(vehicle) {
    participant_ = watchParticipant(domain, "reliability_observer", qos);
    states_ = std::make_unique<runtime::Reader<::uvms::PlantState>>(
        *participant_, runtime::kPlantStateTopic, runtime::ReaderOptions{256, &waker_});
    refs_ = std::make_unique<runtime::Reader<::uvms::Reference>>(
        *participant_, runtime::kReferenceTopic, runtime::ReaderOptions{256, &waker_});
    cmds_ = std::make_unique<runtime::Reader<::uvms::ActuatorCommand>>(
        *participant_, runtime::kActuatorCommandTopic, runtime::ReaderOptions{256, &waker_});
    status_ = std::make_unique<runtime::Reader<::uvms::SupervisorStatus>>(
        *participant_, runtime::kSupervisorStatusTopic, runtime::ReaderOptions{64, &waker_});
    dist_ = std::make_unique<runtime::Reader<::uvms::DisturbanceApplied>>(
        *participant_, runtime::kDisturbanceAppliedTopic, runtime::ReaderOptions{256, &waker_});
    health_ = std::make_unique<runtime::Reader<::uvms::HealthStatus>>(
        *participant_, runtime::kHealthStatusTopic, runtime::ReaderOptions{0, nullptr});
    thread_ = std::thread([this] { loop(); });
  }
  ~Observer() {
    stop_ = true;
    waker_.notify();
    if (thread_.joinable()) thread_.join();
  }
  Observer(const Observer&) = delete;
  Observer& operator=(const Observer&) = delete;

  runtime::Participant& participant() { return *participant_; }

  std::vector<StateRow> states() const {
    std::lock_guard<std::mutex> l(m_);
    return state_rows_;
  }
  std::uint64_t newestStep() const {
    std::lock_guard<std::mutex> l(m_);
    return state_rows_.empty() ? 0 : state_rows_.back().step;
  }
  bool anyState() const {
    std::lock_guard<std::mutex> l(m_);
    return !state_rows_.empty();
  }
  /// Reference position of step k, if seen.
  bool reference(std::uint64_t k, std::array<double, 4>& q) const {
    std::lock_guard<std::mutex> l(m_);
    auto it = ref_q_.find(k);
    if (it == ref_q_.end()) return false;
    q = it->second;
    return true;
  }
  /// Compensation weight of the newest command seen for step k (false if none).
  bool commandWeight(std::uint64_t k, double& w) const {
    std::lock_guard<std::mutex> l(m_);
    auto it = cmd_weight_.find(k);
    if (it == cmd_weight_.end()) return false;
    w = it->second;
    return true;
  }
  /// Steps of every DisturbanceApplied seen (ascending, unique).
  std::vector<std::uint64_t> disturbanceSteps() const {
    std::lock_guard<std::mutex> l(m_);
    return {dist_steps_.begin(), dist_steps_.end()};
  }
  /// Steps of every Reference seen (ascending, unique).
  std::vector<std::uint64_t> referenceSteps() const {
    std::lock_guard<std::mutex> l(m_);
    std::vector<std::uint64_t> out;
    for (const auto& [k, q] : ref_q_) out.push_back(k);
    return out;
  }
  /// Samples with a NaN or infinity anywhere (states, references, commands, disturbances).
  std::uint64_t nonFinite() const { return non_finite_.load(); }
  /// PlantState samples with a NaN or infinity (only the plant writes states).
  std::uint64_t nonFiniteStates() const { return non_finite_states_.load(); }
  std::uint64_t commands() const { return commands_.load(); }
  /// Steps of commands of our vehicle, newest arrival time per step.
  std::int64_t lastCommandArrivalNs() const { return last_cmd_ns_.load(); }
  bool latestStatus(::uvms::SupervisorStatus& s) const { return status_->latest(vehicle_, s); }
  std::uint64_t statuses() const { return statuses_.load(); }
  bool latestHealth(::uvms::HealthStatus& h) const { return health_->latest(vehicle_, h); }
  /// One service in the latest HealthStatus (its element of the parallel sequences).
  struct ServiceHealth {
    bool alive = false;
    bool progressing = false;
    std::string detail;
  };
  bool serviceHealth(const std::string& service, ServiceHealth& out) const {
    ::uvms::HealthStatus h;
    if (!latestHealth(h)) return false;
    for (std::size_t i = 0; i < h.service().size(); ++i)
      if (service == h.service()[i].c_str()) {
        out = ServiceHealth{h.alive()[i], h.progressing()[i], h.detail()[i].c_str()};
        return true;
      }
    return false;
  }

 private:
  void loop() {
    ::uvms::PlantState s;
    ::uvms::Reference r;
    ::uvms::ActuatorCommand c;
    ::uvms::SupervisorStatus st;
    ::uvms::DisturbanceApplied d;
    while (!stop_) {
      waker_.waitFor(20ms, [&] {
        return stop_ || states_->queued() > 0 || refs_->queued() > 0 || cmds_->queued() > 0 ||
               dist_->queued() > 0;
      });
      const std::int64_t now = nowNs();
      while (states_->pop(s)) {
        if (s.vehicle_id() != vehicle_) continue;
        if (!finite4(s.q()) || !finite4(s.qd()) || !std::isfinite(s.t())) {
          ++non_finite_;
          ++non_finite_states_;
        }
        std::lock_guard<std::mutex> l(m_);
        state_rows_.push_back(StateRow{s.step(), now, s.q()});
      }
      while (refs_->pop(r)) {
        if (r.vehicle_id() != vehicle_) continue;
        if (!finite4(r.q()) || !finite4(r.qd()) || !finite4(r.qdd())) {
          ++non_finite_;
          continue;
        }
        std::lock_guard<std::mutex> l(m_);
        ref_q_[r.step()] = r.q();
      }
      while (cmds_->pop(c)) {
        if (c.vehicle_id() != vehicle_) continue;
        if (!finite4(c.tau()) || !finite4(c.tau_mpc())) ++non_finite_;
        ++commands_;
        last_cmd_ns_ = now;
        std::lock_guard<std::mutex> l(m_);
        cmd_weight_[c.step()] = c.weight();
      }
      while (dist_->pop(d)) {
        if (d.vehicle_id() != vehicle_) continue;
        if (!finite4(d.force())) ++non_finite_;
        std::lock_guard<std::mutex> l(m_);
        dist_steps_.insert(d.step());
      }
      while (status_->pop(st))
        if (st.vehicle_id() == vehicle_) ++statuses_;
    }
  }

  std::uint32_t vehicle_;
  runtime::Waker waker_;
  std::unique_ptr<runtime::Participant> participant_;
  std::unique_ptr<runtime::Reader<::uvms::PlantState>> states_;
  std::unique_ptr<runtime::Reader<::uvms::Reference>> refs_;
  std::unique_ptr<runtime::Reader<::uvms::ActuatorCommand>> cmds_;
  std::unique_ptr<runtime::Reader<::uvms::SupervisorStatus>> status_;
  std::unique_ptr<runtime::Reader<::uvms::DisturbanceApplied>> dist_;
  std::unique_ptr<runtime::Reader<::uvms::HealthStatus>> health_;
  mutable std::mutex m_;
  std::vector<StateRow> state_rows_;
  std::map<std::uint64_t, std::array<double, 4>> ref_q_;
  std::map<std::uint64_t, double> cmd_weight_;
  std::set<std::uint64_t> dist_steps_;
  std::atomic<std::uint64_t> non_finite_{0};
  std::atomic<std::uint64_t> non_finite_states_{0};
  std::atomic<std::uint64_t> commands_{0};
  std::atomic<std::uint64_t> statuses_{0};
  std::atomic<std::int64_t> last_cmd_ns_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

inline nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in, nullptr, false);
}

/// Every number in j finite (nlohmann stores NaN/inf as numbers and dumps them as null).
inline bool allFinite(const nlohmann::json& j) {
  if (j.is_number_float()) return std::isfinite(j.get<double>());
  if (j.is_array() || j.is_object()) {
    for (const auto& v : j)
      if (!allFinite(v)) return false;
  }
  return true;
}

// The loop as separately started service processes (each killable on its own).
constexpr std::uint32_t kVehicle = 0;

struct LoopRun {
  std::string dir;
  std::string scenario;
  std::uint32_t domain = 0;
  std::string clock;
  double rate_hz = 250.0;
  std::string run_id;
  std::string qos;  ///< Fast DDS XML for every process ("" = the default file)

  std::vector<std::string> args(const std::string& service) const {
    std::vector<std::string> a = {"--scenario", scenario,    "--vehicle-id", "0",
                                  "--clock",    clock,       "--rate-hz",    std::to_string(rate_hz),
                                  "--out",      dir + "/stats", "--domain", std::to_string(domain),
                                  "--run-id",   run_id};
    if (!qos.empty()) a.insert(a.end(), {"--qos", qos});
    if (service == "plant") a.insert(a.end(), {"--min-state-readers", "6"});
    return a;
  }
  std::string exe(const std::string& service) const {
    return std::string(UVMS_BIN_DIR) + "/uvms-" + service;
  }
  std::unique_ptr<Child> start(const std::string& service) const {
    return std::make_unique<Child>(exe(service), args(service), dir + "/" + service + ".log");
  }
  nlohmann::json stats(const std::string& service) const {
    return readJson(dir + "/stats/" + service + ".stats.json");
  }
};

/// A short copy of the paper scenario: duration/dt as given, the safety section set.
inline LoopRun makeRun(const std::string& name, std::uint32_t domain, const std::string& clock,
            double duration, double dt, const std::string& mode_plan = "rmpf") {
  LoopRun r;
  r.dir = std::string(UVMS_TEST_WORK_DIR) + "/" + name;
  fs::remove_all(r.dir);
  fs::create_directories(r.dir + "/stats");
  nlohmann::json j = readJson(UVMS_PAPER_JSON);
  j["name"] = name;
  j["duration"] = duration;
  j["dt"] = dt;
  j["link_switch_time"] = 0.0;
  j["mode_plan"] = nlohmann::json::array({{{"time", 0.0}, {"mode", mode_plan}}});
  j["safety"] = {{"actuator_limit", {3000, 3000, 1500, 1500}},
                 {"disturbance_limit", {100, 100, 50, 50}},
                 {"command_timeout", 0.02}};
  r.scenario = r.dir + "/scenario.json";
  std::ofstream(r.scenario) << j.dump(2);
  r.domain = domain;
  r.clock = clock;
  r.run_id = name;
  return r;
}

/// A copy of a transport choice (config/qos/udp.xml unless UVMS_TEST_RESTART_QOS names
/// another; the endpoint profiles come from config/qos/endpoints.xml) whose participants announce themselves every 0.5 s and are dropped 2 s after
/// falling silent (Fast DDS default: 20 s). A reliable KEEP_ALL writer keeps a killed reader matched until its
/// participant's lease ends and blocks once 256 samples are unacknowledged: with the default
/// lease a kill -9 throttles the whole realtime loop for ~20 s (docs/reliability.md).
/// Built from udp.xml by default; UVMS_TEST_RESTART_QOS=shm_udp.xml builds it from the
/// SHM + UDP choice (ctest runs the supervisor restart that way too, as shm.*). Over
/// shared memory a restarted process that took its dead predecessor's participant id and
/// SHM ports was not heard for 2-15 s, so the participant takes an id no live peer still
/// maps (runtime/participant_slot.hpp). The other kill tests stay on UDP: over SHM a fuzzy
/// kill has stalled mpc for 1 s.
/// Written once per suite and base (not per test): Fast DDS loads its profiles once per
/// process, so tests run in one process (a gtest filter) must name the same file.
inline std::string shortLeaseQos(const std::string& /*run_dir*/) {
  const std::string dir = UVMS_TEST_WORK_DIR;
  const char* env = std::getenv("UVMS_TEST_RESTART_QOS");
  const std::string base = env != nullptr && *env != '\0' ? env : "udp.xml";
  std::ostringstream text;
  text << std::ifstream(std::string(UVMS_QOS_DIR) + "/" + base).rdbuf();
  std::string xml = text.str();
  const std::string anchor = "<name>uvms</name>";
  const auto at = xml.find(anchor);
  if (at == std::string::npos) return "";
  xml.insert(at + anchor.size(),
             "\n        <builtin><discovery_config>"
             "<leaseDuration><sec>2</sec></leaseDuration>"
             "<leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>"
             "</discovery_config></builtin>");
  const std::string path = dir + "/short_lease_" + base;
  const std::string tmp = path + ".tmp" + std::to_string(getpid());
  std::ofstream(tmp) << xml;
  fs::rename(tmp, path);  // whole or not at all: another test process may be reading it
  std::printf("REPORT restart QoS: %s\n", path.c_str());
  return path;
}

/// The RTPS participant ids a service's log names, one per instance in start order
/// ("participant id N" from the runtime; -1 for "automatic").
inline std::vector<int> participantIds(const std::string& log) {
  std::vector<int> ids;
  std::ifstream in(log);
  std::string line;
  const std::string key = " participant id ";
  while (std::getline(in, line)) {
    const auto at = line.rfind(key);
    if (at == std::string::npos || line.find("dds: participant '") == std::string::npos) continue;
    const std::string v = line.substr(at + key.size());
    ids.push_back(v.rfind("automatic", 0) == 0 ? -1 : std::atoi(v.c_str()));
  }
  return ids;
}

/// A stalled run's account for the test output (CI keeps no work folder): each service's
/// last "still waiting" or warning line.
inline void reportStall(const std::string& dir, std::initializer_list<const char*> services) {
  for (const char* s : services) {
    std::ifstream in(dir + "/" + s + ".log");
    std::string line, last;
    while (std::getline(in, line))
      if (line.find("still waiting") != std::string::npos || line.find("[warning]") != std::string::npos) last = line;
    std::printf("REPORT stalled run, %s: %s\n", s, last.empty() ? "(no warning)" : last.c_str());
  }
}

/// Over shared memory a restarted instance must not take its killed predecessor's
/// participant id: its peers still map that id's SHM ports and would not hear it for ~2 s
/// (runtime/participant_slot.hpp). Over UDP the id may be reused (nothing is mapped).
inline void expectFreshParticipantId(const std::string& log) {
  const std::vector<int> ids = participantIds(log);
  ASSERT_EQ(ids.size(), 2u) << "expected two instances' participant lines in " << log;
  std::printf("REPORT participant ids: killed instance %d, restarted %d\n", ids[0], ids[1]);
  const char* env = std::getenv("UVMS_TEST_RESTART_QOS");
  if (env == nullptr || std::string(env) != "shm_udp.xml") return;  // UDP: ids may repeat
  EXPECT_GE(ids[1], 0) << "the restarted instance left the id to Fast DDS (" << log << ")";
  EXPECT_NE(ids[1], ids[0]) << "the restarted instance took its dead predecessor's id";
}

/// Waits until the observer saw state step >= k (false at timeout).
inline bool waitStep(const Observer& o, std::uint64_t k, std::chrono::seconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (o.anyState() && o.newestStep() >= k) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

inline const char* const kAxes[4] = {"X", "Z", "pitch", "link"};

}  // namespace uvms::reliability_test
