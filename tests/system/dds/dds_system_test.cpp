// System tests: the smoke publisher/subscriber and the QoS dump as real processes.
// Every child is bounded in time (killed and the test failed past its limit) and each test
// uses its own DDS domain so parallel ctest runs and other users do not cross-talk.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <uvms/testing/domains.hpp>

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;

/// A child process with its stdout captured through a pipe.
class Child {
 public:
  Child(const std::string& exe, const std::vector<std::string>& args,
        const std::map<std::string, std::string>& env_override) {
    int fds[2];
    if (pipe(fds) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);

    std::vector<std::string> env;
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string entry(*e);
      const auto name = entry.substr(0, entry.find('='));
      if (env_override.count(name) == 0) env.push_back(entry);
    }
    for (const auto& [k, v] : env_override) env.push_back(k + "=" + v);
    std::vector<char*> envp;
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    std::vector<std::string> argv_s = {exe};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), envp.data()) != 0)
      pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    out_fd_ = fds[0];
    fcntl(out_fd_, F_SETFL, O_NONBLOCK);
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
  }
  bool started() const { return pid_ > 0; }
  void signal(int sig) const { kill(pid_, sig); }

  /// Reads stdout until `text` appears or timeout. True if seen.
  bool wait_for_output(const std::string& text, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (output_.find(text) == std::string::npos) {
      if (Clock::now() >= deadline) return false;
      pollfd p{out_fd_, POLLIN, 0};
      poll(&p, 1, 50);
      drain();
    }
    return true;
  }
  /// Waits for exit; returns the exit code, or -1 after killing it at timeout.
  int wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    int status = 0;
    for (;;) {
      drain();
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) break;
      if (Clock::now() >= deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        reaped_ = true;
        drain();
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    reaped_ = true;
    drain();
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  const std::string& output() const { return output_; }

 private:
  void drain() {
    char buf[4096];
    for (;;) {
      const ssize_t n = read(out_fd_, buf, sizeof buf);
      if (n <= 0) break;
      output_.append(buf, static_cast<std::size_t>(n));
    }
  }
  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool reaped_ = false;
  std::string output_;
};

/// A domain per test slot of this test process's block (docs/testing.md).
std::string domainFor(int test_index) {
  return std::to_string(uvms::testing::domain(test_index));
}

std::map<std::string, std::string> profile_env(const char* file) {
  return {{"UVMS_QOS_FILES", std::string(UVMS_QOS_DIR) + "/" + file}};
}

void exchangePlantState(const char* profile_file, int test_index, const std::string& expect_transports) {
  const auto env = profile_env(profile_file);
  const std::vector<std::string> common = {"--mode", "state", "--domain", domainFor(test_index),
                                           "--vehicle", "7", "--count", "20"};
  std::vector<std::string> sub_args = common;
  sub_args.insert(sub_args.end(), {"--timeout", "10"});
  Child sub(UVMS_SMOKE_SUB, sub_args, env);
  Child pub(UVMS_SMOKE_PUB, common, env);
  ASSERT_TRUE(sub.started() && pub.started());
  const int sub_rc = sub.wait_exit(std::chrono::seconds(12));
  const int pub_rc = pub.wait_exit(std::chrono::seconds(6));
  EXPECT_EQ(sub_rc, 0) << sub.output();
  EXPECT_EQ(pub_rc, 0);
  EXPECT_NE(sub.output().find("transports=" + expect_transports + "\n"), std::string::npos)
      << sub.output();
  EXPECT_NE(sub.output().find("OK"), std::string::npos);
}

}  // namespace

TEST(DdsSmoke, PlantStateOverDefaultProfile) {
  exchangePlantState("shm_udp.xml", 0, "SHM+UDPv4");
}

TEST(DdsSmoke, PlantStateOverUdpProfile) { exchangePlantState("udp.xml", 1, "UDPv4"); }

TEST(DdsSmoke, StatusReachesLateJoiner) {
  const auto env = profile_env("shm_udp.xml");
  const std::vector<std::string> common = {"--mode", "status", "--domain", domainFor(2),
                                           "--vehicle", "3"};
  Child pub(UVMS_SMOKE_PUB, common, env);
  ASSERT_TRUE(pub.started());
  ASSERT_TRUE(pub.wait_for_output("WRITTEN", std::chrono::seconds(8)));
  // The reader is created strictly after the write: only durability can deliver it.
  std::vector<std::string> sub_args = common;
  sub_args.insert(sub_args.end(), {"--timeout", "8"});
  Child sub(UVMS_SMOKE_SUB, sub_args, env);
  ASSERT_TRUE(sub.started());
  EXPECT_EQ(sub.wait_exit(std::chrono::seconds(10)), 0) << sub.output();
  // SIGTERM is the services' stop path: the publisher must exit cleanly (code 0).
  pub.signal(SIGTERM);
  EXPECT_EQ(pub.wait_exit(std::chrono::seconds(5)), 0);
}

// The lockstep streams are TRANSIENT_LOCAL: a writer that learns of a reader only after
// it wrote (its SEDP delayed by packet loss or by secure handshakes) still delivers those
// samples. With VOLATILE this run stalled lockstep at step 0 (docs/qos.md).
TEST(DdsSmoke, LockstepSamplesReachReaderMatchedAfterTheWrite) {
  const auto env = profile_env("shm_udp.xml");
  const std::vector<std::string> common = {"--mode", "state", "--domain", domainFor(3),
                                           "--vehicle", "5", "--count", "20"};
  std::vector<std::string> pub_args = common;
  pub_args.push_back("--before-match");
  Child pub(UVMS_SMOKE_PUB, pub_args, env);
  ASSERT_TRUE(pub.started());
  ASSERT_TRUE(pub.wait_for_output("WRITTEN", std::chrono::seconds(8))) << pub.output();
  std::vector<std::string> sub_args = common;
  sub_args.insert(sub_args.end(), {"--timeout", "8"});
  Child sub(UVMS_SMOKE_SUB, sub_args, env);
  ASSERT_TRUE(sub.started());
  EXPECT_EQ(sub.wait_exit(std::chrono::seconds(10)), 0) << sub.output();
  EXPECT_EQ(pub.wait_exit(std::chrono::seconds(10)), 0) << pub.output();
}

namespace {
std::vector<std::string> endpointLines(const std::string& dump) {
  std::vector<std::string> lines;
  std::istringstream in(dump);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("writer ", 0) == 0 || line.rfind("reader ", 0) == 0) lines.push_back(line);
  return lines;
}
std::string lineOf(const std::vector<std::string>& lines, const std::string& prefix) {
  for (const auto& l : lines)
    if (l.rfind(prefix + " ", 0) == 0) return l;
  return "";
}
}  // namespace

// One QoS definition: every transport choice loads endpoints.xml beside it, so the endpoint
// profiles are the same in all of them by construction; what differs is the participant's
// transports and discovery, each choice's file defines nothing else, and the endpoint values
// are the ones docs/qos.md gives reasons for (a typo in XML parses as a default).
TEST(UvmsDdsQos, TransportChoicesDifferOnlyInTheParticipantAndEndpointsAreAsIntended) {
  const std::string dir = UVMS_QOS_DIR;
  Child def(UVMS_QOS_DUMP, {"--qos", dir + "/shm_udp.xml"}, {});
  ASSERT_EQ(def.wait_exit(std::chrono::seconds(10)), 0) << def.output();
  Child udp(UVMS_QOS_DUMP, {"--qos", dir + "/udp.xml"}, {});
  ASSERT_EQ(udp.wait_exit(std::chrono::seconds(10)), 0) << udp.output();
  // Fast DDS rejects the whole file when the server's host name does not resolve (it is the
  // compose service `discovery`): a copy names localhost.
  const std::string copy = ::testing::TempDir() + "/discovery_client.xml";
  {
    std::ifstream in(dir + "/discovery_client.xml");
    std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string name = "<address>discovery</address>";
    ASSERT_NE(xml.find(name), std::string::npos);
    xml.replace(xml.find(name), name.size(), "<address>localhost</address>");
    std::ofstream(copy) << xml;
  }
  Child client(UVMS_QOS_DUMP, {"--qos", dir + "/endpoints.xml," + copy}, {});
  ASSERT_EQ(client.wait_exit(std::chrono::seconds(10)), 0) << client.output();
  // endpoints.xml is added from the choice's folder.
  EXPECT_NE(def.output().find("files endpoints.xml + shm_udp.xml\n"), std::string::npos) << def.output();
  EXPECT_NE(udp.output().find("files endpoints.xml + udp.xml\n"), std::string::npos) << udp.output();

  EXPECT_NE(def.output().find("participant transports=SHM+UDPv4\n"), std::string::npos);
  EXPECT_NE(udp.output().find("participant transports=UDPv4\n"), std::string::npos);
  EXPECT_NE(client.output().find("participant transports=UDPv4\n"), std::string::npos);
  EXPECT_NE(client.output().find("participant discovery=CLIENT servers=1\n"), std::string::npos) << client.output();
  EXPECT_NE(def.output().find("participant discovery=SIMPLE servers=0\n"), std::string::npos) << def.output();
  // The SHM descriptor's settings are applied (a typo in its XML parses as the default).
  EXPECT_NE(def.output().find("participant shm segment_size=4194304 port_queue_capacity=4096 healthy_check_timeout_ms=1000\n"),
            std::string::npos)
      << def.output();
  EXPECT_EQ(udp.output().find("participant shm "), std::string::npos);
  const auto a = endpointLines(def.output());
  EXPECT_EQ(a.size(), 16u);  // 8 profiles x (writer, reader)
  EXPECT_EQ(a, endpointLines(udp.output()));
  EXPECT_EQ(a, endpointLines(client.output()));
  // A transport choice holds no endpoint profile (else it would shadow endpoints.xml's).
  for (const char* choice : {"shm_udp.xml", "udp.xml", "discovery_client.xml"}) {
    std::ifstream in(dir + "/" + choice);
    const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(xml.find("<data_writer"), std::string::npos) << choice;
    EXPECT_EQ(xml.find("<data_reader"), std::string::npos) << choice;
  }
  // Readers ask for no liveliness lease (docs/qos.md): a leased reader wakes Fast DDS's
  // event thread on every sample.
  for (const char* name : {"uvms.lockstep", "uvms.realtime", "uvms.status", "uvms.progress", "uvms.bench"})
    EXPECT_NE(lineOf(a, std::string("reader ") + name).find("liveliness_lease=inf"), std::string::npos) << name;
  for (const char* end : {"writer", "reader"}) {
    const std::string e(end);
    const auto lock = lineOf(a, e + " uvms.lockstep");
    EXPECT_NE(lock.find("reliability=RELIABLE history=KEEP_ALL durability=TRANSIENT_LOCAL"), std::string::npos) << lock;
    // One endpoint serves every vehicle of its process: 256 instances of 256 samples. A
    // writer reserves 64 vehicles' window and makes payloads as needed (endpoints.xml).
    EXPECT_NE(lock.find(e == "writer" ? "limits=65536/256/256/16384 memory=DYNAMIC_REUSABLE "
                                      : "limits=65536/256/256/64 memory=PREALLOCATED "),
              std::string::npos)
        << lock;
    // Real-time writers of the same streams never block on a slow or dead reader.
    const auto rt = lineOf(a, e + " uvms.realtime");
    EXPECT_NE(rt.find("reliability=RELIABLE history=KEEP_LAST:4 durability=TRANSIENT_LOCAL"), std::string::npos) << rt;
    EXPECT_NE(rt.find("limits=1024/256/4/4 memory=PREALLOCATED "), std::string::npos) << rt;
    const auto status = lineOf(a, e + " uvms.status");
    EXPECT_NE(status.find("reliability=RELIABLE history=KEEP_LAST:1 durability=TRANSIENT_LOCAL"), std::string::npos) << status;
    // Progress: the newest step only, never lost, repaired at the lockstep heartbeat.
    const auto progress = lineOf(a, e + " uvms.progress");
    EXPECT_NE(progress.find(std::string("reliability=RELIABLE history=KEEP_LAST:") + (e == "writer" ? "1" : "8") +
                            " durability=TRANSIENT_LOCAL"),
              std::string::npos)
        << progress;
    if (e == "writer") {
      EXPECT_NE(progress.find("heartbeat=0.005000000"), std::string::npos) << progress;
    }
    const auto req = lineOf(a, e + " uvms.request");
    EXPECT_NE(req.find("reliability=RELIABLE history=KEEP_ALL durability=VOLATILE"), std::string::npos) << req;
    // max_samples must cover max_instances x max_samples_per_instance, or Fast DDS refuses
    // to create the endpoint.
    EXPECT_NE(req.find("limits=16384/256/64/"), std::string::npos) << req;
    const auto hb = lineOf(a, e + " uvms.heartbeat");
    EXPECT_NE(hb.find("reliability=BEST_EFFORT history=KEEP_LAST:1 durability=VOLATILE deadline=1.0 liveliness_lease=2.0"),
              std::string::npos) << hb;
    if (e == "writer") {
      // Periodic heartbeats only on the per-step streams (docs/qos.md).
      EXPECT_NE(lock.find("heartbeat=0.005000000 piggyback=off"), std::string::npos) << lock;
      EXPECT_NE(rt.find("heartbeat=0.005000000 piggyback=off"), std::string::npos) << rt;
      EXPECT_NE(status.find("piggyback=on"), std::string::npos) << status;
    }
    const auto bench = lineOf(a, e + " uvms.bench");
    EXPECT_NE(bench.find("reliability=RELIABLE history=KEEP_LAST:1"), std::string::npos) << bench;
  }
}
