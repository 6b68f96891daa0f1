// uvms-supervisor + uvmsctl as real processes on a private DDS domain: a bad mode is
// refused before DDS (exit 2), no supervisor gives exit 3, a request is acked and changes
// the status, a repeated mode is a no-op, a repeated request id is answered again and
// applied once, SIGTERM stops the supervisor cleanly (exit 0)
// and it writes its switch log with the request in it.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/topics.hpp>
#include <uvms/testing/domains.hpp>

extern char** environ;

namespace {

namespace fs = std::filesystem;

struct Proc {
  pid_t pid = -1;
};

/// stderr goes to err_file, or with stdout when err_file is empty.
Proc spawn(const std::vector<std::string>& args, const std::string& out_file,
           const std::string& err_file = {}) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (err_file.empty())
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
  else
    posix_spawn_file_actions_addopen(&fa, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  Proc p;
  if (posix_spawn(&p.pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) p.pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return p;
}

/// Exit code, or -1 on timeout (then killed) / abnormal end.
int waitFor(Proc p, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < until) {
    const pid_t r = waitpid(p.pid, &status, WNOHANG);
    if (r == p.pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(p.pid, SIGKILL);
  waitpid(p.pid, &status, 0);
  return -1;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class SupervisorCtl : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("uvms_supervisor_ctl_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    // A domain of this test process's own, so "no supervisor" never sees another test's.
    setenv("UVMS_DDS_DOMAIN", std::to_string(uvms::testing::domain()).c_str(), 1);
    setenv("UVMS_LOG_LEVEL", "info", 1);
    setenv("UVMS_QOS_FILES", UVMS_CTL_QOS_FILE, 1);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Runs uvmsctl; `out` gets stdout then stderr. A Fast DDS warning on stderr (an SHM
  /// port of an earlier test found dead) would break a JSON parse of the merged text,
  /// so `--json` output is parsed from `json_out`, stdout alone.
  int ctl(const std::vector<std::string>& args, std::string& out, double timeout = 15.0,
          std::string* json_out = nullptr) {
    std::vector<std::string> full{UVMSCTL_EXE};
    full.insert(full.end(), args.begin(), args.end());
    const std::string file = (dir_ / "ctl.out").string();
    const std::string err = (dir_ / "ctl.err").string();
    const int rc = waitFor(spawn(full, file, err), timeout);
    const std::string std_out = slurp(file);
    out = std_out + slurp(err);
    if (json_out != nullptr) *json_out = std_out;
    return rc;
  }

  fs::path dir_;
};

TEST_F(SupervisorCtl, BadInputIsRefusedBeforeDds) {
  std::string out;
  EXPECT_EQ(ctl({"mode", "fast"}, out), 2);
  EXPECT_NE(out.find("allowed: mpc, rmpf, hold"), std::string::npos) << out;
  EXPECT_EQ(ctl({"mode", "rmpf", "--timeout", "-1"}, out), 2);
  EXPECT_NE(out.find("--timeout"), std::string::npos) << out;
  EXPECT_EQ(ctl({"mode", "rmpf", "--at", "inf"}, out), 2) << out;
  EXPECT_EQ(ctl({"frobnicate"}, out), 2) << out;
}

TEST_F(SupervisorCtl, NoSupervisorGivesExit3) {
  std::string out;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(ctl({"mode", "mpc", "--timeout", "1"}, out), 3);
  EXPECT_NE(out.find("no supervisor answered within 1 s"), std::string::npos) << out;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 8.0);
  EXPECT_EQ(ctl({"status", "--timeout", "1"}, out), 3) << out;
}

TEST_F(SupervisorCtl, RequestIsAckedAndChangesTheStatus) {
  const std::string out_dir = (dir_ / "stats").string();
  fs::create_directories(out_dir);
  Proc sup = spawn({UVMS_SUPERVISOR_EXE, "--scenario", UVMS_PAPER_SCENARIO, "--clock", "realtime",
                    "--mode-plan", "0:mpc", "--out", out_dir, "--run-id", "ctl_test"},
                   (dir_ / "supervisor.log").string());
  ASSERT_GT(sup.pid, 0);
  std::string out;
  // Transient-local: a tool started after the supervisor sees its status.
  std::string json_text;
  ASSERT_EQ(ctl({"status", "--json", "--timeout", "10"}, out, 15.0, &json_text), 0)
      << out << slurp((dir_ / "supervisor.log").string());
  auto j = nlohmann::json::parse(json_text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << out;
  EXPECT_EQ(j["mode"], "mpc");
  EXPECT_EQ(j["switch_count"], 1);

  // The text view with the supervisor alone: no service publishes loop statistics, so no
  // loop rows (once printed as late/missing/p99 = 0), the headline does not claim health,
  // and every line fits 100 columns.
  ASSERT_EQ(ctl({"status", "--timeout", "10"}, out, 15.0, &json_text), 0) << out;
  EXPECT_EQ(json_text.find("\n  loop "), std::string::npos) << json_text;
  EXPECT_EQ(json_text.find("late"), std::string::npos) << json_text;
  EXPECT_EQ(json_text.find("ok: all alive"), std::string::npos) << json_text;
  for (std::size_t pos = 0, nl; (nl = json_text.find('\n', pos)) != std::string::npos; pos = nl + 1)
    EXPECT_LE(nl - pos, 100u) << json_text.substr(pos, nl - pos);

  ASSERT_EQ(ctl({"mode", "rmpf", "--timeout", "10"}, out), 0) << out;
  EXPECT_NE(out.find("accepted"), std::string::npos) << out;
  ASSERT_EQ(ctl({"status", "--json", "--timeout", "10"}, out, 15.0, &json_text), 0) << out;
  j = nlohmann::json::parse(json_text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << out;
  EXPECT_EQ(j["mode"], "rmpf");
  EXPECT_EQ(j["previous_mode"], "mpc");
  EXPECT_EQ(j["switch_count"], 2);
  EXPECT_EQ(j["blend_to"], 1.0);

  ASSERT_EQ(ctl({"mode", "rmpf", "--timeout", "10"}, out), 0) << out;
  EXPECT_NE(out.find("already rmpf"), std::string::npos) << out;

  // A requester retrying (its ack lost) sends the same request id again: each copy is
  // answered with the same ack, and the switch is scheduled once.
  {
    uvms::runtime::ParticipantOptions po;
    po.domain_id = static_cast<std::uint32_t>(std::atoi(std::getenv("UVMS_DDS_DOMAIN")));
    po.name = "ctl_test_peer";
    uvms::runtime::Participant peer(po);
    uvms::runtime::Waker waker;
    uvms::runtime::Reader<::uvms::RequestAck> acks(peer, uvms::runtime::kRequestAckTopic, {16, &waker});
    uvms::runtime::Writer<::uvms::ModeRequest> requests(peer, uvms::runtime::kModeRequestTopic);
    ASSERT_TRUE(requests.waitForMatched(1, std::chrono::milliseconds(10000)));
    ASSERT_TRUE(acks.waitForMatched(1, std::chrono::milliseconds(10000)));
    ::uvms::ModeRequest req;
    req.vehicle_id(0);
    req.request_id(4242);
    req.requester("ctl_test_peer");
    req.mode(::uvms::MODE_MPC);
    req.at_time(-1.0);
    std::vector<std::string> reasons;
    for (int copy = 0; copy < 3; ++copy) {
      // Resent (same id) each second until acked, as uvmsctl does: acks are VOLATILE, and
      // our reader matching the ack writer does not mean the writer has matched our reader
      // yet, so the first ack can be written before it and lost.
      ASSERT_TRUE(requests.write(req));
      auto resend_at = std::chrono::steady_clock::now() + std::chrono::seconds(1);
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      ::uvms::RequestAck ack;
      bool got = false;
      while (!got && std::chrono::steady_clock::now() < until) {
        if (std::chrono::steady_clock::now() >= resend_at) {
          ASSERT_TRUE(requests.write(req));
          resend_at += std::chrono::seconds(1);
        }
        waker.waitFor(std::chrono::milliseconds(100), [&] { return acks.queued() > 0; });
        while (!got && acks.pop(ack))
          if (ack.request_id() == 4242) {
            got = true;
            EXPECT_TRUE(ack.accepted()) << ack.reason();
            reasons.push_back(ack.reason().c_str());
          }
      }
      ASSERT_TRUE(got) << "no ack for copy " << copy;
    }
    EXPECT_EQ(reasons[1], reasons[0]);
    EXPECT_EQ(reasons[2], reasons[0]);
    EXPECT_NE(reasons[0].find("switch to mpc scheduled"), std::string::npos) << reasons[0];
  }
  // (No plant runs here, so the switch stays scheduled; the counters below show it was
  // accepted once.)

  // Another vehicle's request is ignored (its own supervisor answers it), not rejected.
  // 6 s: the request is written only once matched, and discovery under load takes seconds.
  ASSERT_EQ(ctl({"mode", "rmpf", "--vehicle-id", "7", "--timeout", "6"}, out), 3) << out;
  EXPECT_NE(out.find("no supervisor answered"), std::string::npos) << out;

  kill(sup.pid, SIGTERM);
  EXPECT_EQ(waitFor(sup, 5.0), 0) << slurp((dir_ / "supervisor.log").string());
  const auto log = nlohmann::json::parse(slurp(out_dir + "/supervisor.switches.json"));
  ASSERT_EQ(log["switches"].size(), 2u);
  EXPECT_EQ(log["switches"][1]["to"], "rmpf");
  EXPECT_EQ(log["switches"][1]["source"], "request");
  const auto stats = nlohmann::json::parse(slurp(out_dir + "/supervisor.stats.json"));
  EXPECT_EQ(stats["requests_accepted"], 3);  // rmpf, "already rmpf", mpc (once, not 3 times)
  EXPECT_EQ(stats["requests_rejected"], 0);
  EXPECT_GE(stats["requests_repeated"].get<int>(), 2);  // uvmsctl's own resends may add some
  // uvmsctl resends each second until answered: the one request is seen several times.
  EXPECT_GE(stats["requests_other_vehicles_ignored"].get<int>(), 1);
}

}  // namespace
