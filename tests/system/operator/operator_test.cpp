// uvmsctl inject/clear/list/topics/echo/record against the real executables.
//  - Bad input (every case of issue #4): exit 2 with one line naming the argument, and
//    nothing reaches the injector (its list revision and request counters are unchanged).
//  - Bad requests published by another participant (this test, bypassing uvmsctl) are
//    rejected by the injector with a reason naming the field; nothing changes.
//  - No injector: exit 3 "no disturbance injector answered".
//  - A short real-time loop (uvms-launch): each shape injected from the CLI is in the
//    DisturbanceApplied stream (recorded by the launcher, and by `uvmsctl echo`) exactly as
//    sim::DisturbanceSpec::at(t), the plant responds to it, `topics` sees the loop and
//    `record` writes the launcher's CSV format.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <uvms/app/io.hpp>
#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/topics.hpp>
#include <uvms/sim/disturbance.hpp>

#include "process_util.hpp"
#include <uvms/testing/domains.hpp>

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace std::chrono_literals;
using namespace uvms::test;

/// Slot `slot` of this test process's domain block (docs/testing.md).
int domainFor(int slot) { return uvms::testing::domain(slot); }

class Operator : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::path(UVMS_OPERATOR_WORK_DIR) / (name + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    setenv("UVMS_LOG_LEVEL", "info", 1);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  int ctl(const std::vector<std::string>& args, std::string& out, double timeout = 30.0) {
    std::vector<std::string> full{UVMSCTL_EXE};
    full.insert(full.end(), args.begin(), args.end());
    const std::string file = (dir_ / ("ctl_" + std::to_string(calls_++) + ".out")).string();
    const int rc = waitFor(spawn(full, file), timeout);
    out = slurp(file);
    return rc;
  }
  json ctlJson(const std::vector<std::string>& args) {
    std::string out;
    const int rc = ctl(args, out);
    EXPECT_EQ(rc, 0) << out;
    const auto brace = out.find('{');
    if (brace == std::string::npos) return json();
    return json::parse(out.substr(brace, out.find('\n', brace) - brace), nullptr, false);
  }
  /// A copy of the paper scenario with this duration and disturbance list.
  std::string scenario(double duration, const json& disturbances) {
    json j = json::parse(slurp(UVMS_PAPER_JSON));
    j["duration"] = duration;
    j["link_switch_time"] = duration / 2;
    j["pitch_window"] = duration / 2;
    j["disturbances"] = disturbances;
    const std::string path = (dir_ / "scenario.json").string();
    std::ofstream(path) << j.dump(2);
    return path;
  }

  fs::path dir_;
  int calls_ = 0;
};

// ---------------------------------------------------------------------------------------

TEST_F(Operator, NoInjectorGivesExit3) {
  setenv("UVMS_DDS_DOMAIN", std::to_string(domainFor(1)).c_str(), 1);
  std::string out;
  EXPECT_EQ(ctl({"list", "--timeout", "1"}, out), 3) << out;
  EXPECT_NE(out.find("no disturbance injector answered within 1 s"), std::string::npos) << out;
  EXPECT_EQ(ctl({"inject", "--axis", "x", "--shape", "step", "--amplitude", "5", "--timeout", "1"}, out), 3) << out;
  EXPECT_NE(out.find("no disturbance injector answered"), std::string::npos) << out;
  EXPECT_EQ(ctl({"clear", "--all", "--timeout", "1"}, out), 3) << out;
  EXPECT_EQ(ctl({"echo", "uvms/plant/state", "--count", "1", "--timeout", "1"}, out), 3) << out;
  EXPECT_NE(out.find("no sample on uvms/plant/state"), std::string::npos) << out;
}

// ---------------------------------------------------------------------------------------

// UVMS_DDS_STATISTICS=1: the service publishes Fast DDS statistics topics (discovery shows
// their writers); a bad value stops it at start with one line naming the variable.
TEST_F(Operator, StatisticsFlagPublishesStatisticsTopics) {
  setenv("UVMS_DDS_DOMAIN", std::to_string(domainFor(0)).c_str(), 1);
  const std::string scen = scenario(1000.0, json::array());
  setenv("UVMS_DDS_STATISTICS", "BOGUS_TOPIC", 1);
  Proc bad = spawn({UVMS_DISTURBANCE_EXE, "--scenario", scen, "--clock", "realtime", "--out",
                    (dir_ / "stats_bad").string()},
                   (dir_ / "bad.log").string());
  EXPECT_NE(waitFor(bad, 20.0), 0);
  EXPECT_NE(slurp((dir_ / "bad.log").string()).find("UVMS_DDS_STATISTICS: 'BOGUS_TOPIC'"),
            std::string::npos)
      << slurp((dir_ / "bad.log").string());

  setenv("UVMS_DDS_STATISTICS", "1", 1);
  Proc inj = spawn({UVMS_DISTURBANCE_EXE, "--scenario", scen, "--clock", "realtime", "--out",
                    (dir_ / "stats").string(), "--ready-timeout", "60"},
                   (dir_ / "disturbance.log").string());
  unsetenv("UVMS_DDS_STATISTICS");  // uvmsctl itself without statistics
  ASSERT_GT(inj.pid, 0);
  json topics;
  int stat_topics = 0;
  for (int attempt = 0; attempt < 5 && stat_topics < 10; ++attempt) {
    topics = ctlJson({"topics", "--json", "--wait", "2"});
    stat_topics = 0;
    for (const auto& t : topics["topics"]) {
      if (t["topic"].get<std::string>().rfind("_fastdds_statistics_", 0) != 0) continue;
      for (const auto& w : t["writers"])
        if (w["participant"].get<std::string>().find("disturbance") != std::string::npos) {
          ++stat_topics;
          break;
        }
    }
  }
  RecordProperty("statistics_topics", std::to_string(stat_topics));
  // 17 topics asked for; discovery of all of them within the wait is not guaranteed on a
  // loaded machine, so at least the bulk of them.
  EXPECT_GE(stat_topics, 10) << topics.dump();
  EXPECT_EQ(stop(inj), 0) << slurp((dir_ / "disturbance.log").string());
}

// ---------------------------------------------------------------------------------------

/// Shared-memory files pid maps (/proc/pid/maps lines naming /dev/shm).
int shmMappings(pid_t pid) {
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  int n = 0;
  for (std::string line; std::getline(maps, line);)
    if (line.find("/dev/shm/") != std::string::npos) ++n;
  return n;
}

// A tool call leaves nothing in a service: uvmsctl talks UDP, so the service maps no port of
// it (Fast DDS keeps a peer's SHM port mapped for the life of the process: over SHM every
// call added mappings, and the services' memory grew for as long as tools were used).
TEST_F(Operator, ToolCallsLeaveNoMappingInTheService) {
  setenv("UVMS_DDS_DOMAIN", std::to_string(domainFor(2)).c_str(), 1);
  const std::string scen = scenario(1000.0, json::array());
  Proc inj = spawn({UVMS_DISTURBANCE_EXE, "--scenario", scen, "--clock", "realtime", "--out",
                    (dir_ / "stats").string(), "--ready-timeout", "60"},
                   (dir_ / "disturbance.log").string());
  ASSERT_GT(inj.pid, 0);
  std::string out;
  ASSERT_EQ(ctl({"list"}, out), 0) << out;  // the first answer: the injector is up
  const int before = shmMappings(inj.pid);
  ASSERT_GT(before, 0) << "the injector itself maps its own segments";
  for (int i = 0; i < 6; ++i) ASSERT_EQ(ctl({"list"}, out), 0) << out;
  const int after = shmMappings(inj.pid);
  RecordProperty("shm_mappings", std::to_string(before) + " -> " + std::to_string(after));
  EXPECT_EQ(after, before) << "shared-memory mappings of the injector grew with 6 tool calls";
  EXPECT_EQ(stop(inj), 0) << slurp((dir_ / "disturbance.log").string());
}

// ---------------------------------------------------------------------------------------

struct Bad {
  std::vector<std::string> args;
  std::string names;  ///< the one line must name this
};

TEST_F(Operator, BadInputIsRefusedAndChangesNothing) {
  const int domain = domainFor(0);
  setenv("UVMS_DDS_DOMAIN", std::to_string(domain).c_str(), 1);
  const json base = json::array({{{"id", "base_step"}, {"axis", "z"}, {"shape", "step"},
                                  {"amplitude", 3.0}, {"start", 1.0}}});
  const std::string scen = scenario(1000.0, base);
  const std::string stats = (dir_ / "stats").string();
  Proc inj = spawn({UVMS_DISTURBANCE_EXE, "--scenario", scen, "--clock", "realtime", "--out", stats,
                    "--ready-timeout", "120", "--max-amplitude", "500"},
                   (dir_ / "disturbance.log").string());
  ASSERT_GT(inj.pid, 0);

  // This process is "any other participant": a reader of the applied forces (the injector
  // serves requests once one matched) and a raw request writer that skips uvmsctl's checks.
  uvms::runtime::ParticipantOptions po;
  po.domain_id = static_cast<std::uint32_t>(domain);
  po.name = "operator_test";
  uvms::runtime::Participant participant(po);
  uvms::runtime::Waker waker;
  uvms::runtime::Reader<uvms::DisturbanceApplied> applied(participant, uvms::runtime::kDisturbanceAppliedTopic,
                                                      {256, &waker});
  uvms::runtime::Reader<uvms::RequestAck> acks(participant, uvms::runtime::kRequestAckTopic, {64, &waker});
  uvms::runtime::Writer<uvms::DisturbanceRequest> requests(participant, uvms::runtime::kDisturbanceRequestTopic);

  const json before = ctlJson({"list", "--json", "--timeout", "20"});
  ASSERT_TRUE(before.is_object()) << slurp((dir_ / "disturbance.log").string());
  ASSERT_EQ(before["disturbances"].size(), 1u) << before.dump();
  EXPECT_EQ(before["disturbances"][0]["name"], "base_step");
  EXPECT_EQ(before["limits"]["max_amplitude"], 500.0);
  EXPECT_EQ(before["limits"]["max_frequency_hz"], 500.0);  // 1 / (2 dt), dt = 1 ms

  const std::vector<std::string> x_step{"inject", "--axis", "x", "--shape", "step", "--timeout", "20"};
  auto with = [&](std::vector<std::string> base_args, const std::vector<std::string>& more) {
    base_args.insert(base_args.end(), more.begin(), more.end());
    return base_args;
  };
  const std::vector<Bad> cases{
      {{"inject", "--axis", "y", "--shape", "step", "--amplitude", "1"}, "--axis"},
      {{"inject", "--axis", "x", "--shape", "triangle", "--amplitude", "1"}, "--shape"},
      {with(x_step, {"--amplitude", "nan"}), "--amplitude"},
      {with(x_step, {"--amplitude", "inf"}), "--amplitude"},
      {with(x_step, {"--amplitude", "12abc"}), "--amplitude"},
      {with(x_step, {"--amplitude", "501"}), "--amplitude"},   // > the injector's limit
      {with(x_step, {"--amplitude", "1", "--offset", "-600"}), "--offset"},
      {with(x_step, {"--amplitude", "1", "--phase", "inf"}), "--phase"},
      {with(x_step, {"--amplitude", "1", "--duration", "0"}), "--duration"},
      {with(x_step, {"--amplitude", "1", "--duration", "-2"}), "--duration"},
      {with(x_step, {"--amplitude", "1", "--duration", "nan"}), "--duration"},
      {with(x_step, {"--amplitude", "1", "--start", "yesterday"}), "--start"},
      {with(x_step, {"--amplitude", "1", "--start", "-3"}), "--start"},
      {with(x_step, {"--amplitude", "1", "--start", "1e300"}), "--start"},
      {{"inject", "--axis", "x", "--shape", "step", "--amplitude", "1", "--timeout", "0"}, "--timeout"},
      {{"inject", "--axis", "x", "--shape", "sine", "--amplitude", "1"}, "--frequency or --period"},
      {{"inject", "--axis", "x", "--shape", "sine", "--amplitude", "1", "--frequency", "-1"}, "--frequency"},
      {{"inject", "--axis", "x", "--shape", "sine", "--amplitude", "1", "--frequency", "501", "--timeout", "20"}, "--frequency"},
      {{"inject", "--axis", "x", "--shape", "sine", "--amplitude", "1", "--period", "0"}, "--period"},
      {{"inject", "--axis", "x", "--shape", "sine", "--amplitude", "1", "--frequency", "1", "--period", "1"}, "--period"},
      {{"inject", "--axis", "x", "--shape", "pulse", "--amplitude", "1", "--frequency", "1"}, "--width"},
      {{"inject", "--axis", "x", "--shape", "pulse", "--amplitude", "1", "--frequency", "2", "--width", "0.6"}, "--width"},
      {{"inject", "--axis", "x", "--shape", "ramp", "--amplitude", "1"}, "--duration"},
      {{"inject", "--axis", "x", "--shape", "ramp", "--amplitude", "100", "--duration", "10", "--timeout", "20"}, "--amplitude"},
      {{"inject", "--axis", "x", "--shape", "step"}, "--amplitude"},  // required
      {{"clear"}, "exactly one of"},
      {{"clear", "--axis", "x", "--id", "1"}, "exactly one of"},
      {{"clear", "--axis", "q"}, "--axis"},
      {{"clear", "--id", "0"}, "--id"},
      {{"echo", "uvms/nothing"}, "TOPIC"},
      {{"echo", "uvms/plant/state", "--count", "-1"}, "--count"},
      {{"record"}, "--out"},
      {{"record", "--out", (dir_ / "r.csv").string(), "--duration", "-1"}, "--duration"},
      {{"topics", "--wait", "0"}, "--wait"},
  };
  for (const auto& c : cases) {
    std::string out;
    EXPECT_EQ(ctl(c.args, out), 2) << c.args[0] << " " << c.args.back() << ": " << out;
    EXPECT_NE(out.find(c.names), std::string::npos) << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << "one line: " << out;
  }
  EXPECT_FALSE(fs::exists(dir_ / "r.csv"));

  // Service side: the same kinds of bad request, written directly.
  ASSERT_TRUE(requests.waitForMatched(1, 20s));
  ASSERT_TRUE(acks.waitForMatched(1, 20s));
  auto good = [] {
    uvms::DisturbanceRequest r;
    r.op(uvms::DISTURBANCE_ADD);
    r.axis(0);
    r.shape(uvms::SHAPE_STEP);
    r.amplitude(1.0);
    r.start(-1.0);
    return r;
  };
  struct Raw {
    uvms::DisturbanceRequest req;
    std::string field;
  };
  std::vector<Raw> raw;
  raw.push_back({good(), "amplitude"});
  raw.back().req.amplitude(NAN);
  raw.push_back({good(), "amplitude"});
  raw.back().req.amplitude(1e5);
  raw.push_back({good(), "axis"});
  raw.back().req.axis(9);
  raw.push_back({good(), "shape"});
  raw.back().req.shape(static_cast<uvms::DisturbanceShape>(17));
  raw.push_back({good(), "op"});
  raw.back().req.op(static_cast<uvms::DisturbanceOp>(9));
  raw.push_back({good(), "frequency_hz"});
  raw.back().req.shape(uvms::SHAPE_SINE);
  raw.back().req.frequency_hz(1e6);
  raw.push_back({good(), "duration"});
  raw.back().req.shape(uvms::SHAPE_RAMP);
  raw.push_back({good(), "start"});
  raw.back().req.start(INFINITY);
  raw.push_back({good(), "width"});
  raw.back().req.shape(uvms::SHAPE_PULSE);
  raw.push_back({good(), "disturbance_id"});
  raw.back().req.op(uvms::DISTURBANCE_CLEAR_ID);
  raw.back().req.disturbance_id(999);
  std::uint64_t id = 1000;
  for (auto& r : raw) {
    r.req.request_id(++id);
    r.req.requester("operator_test");
    ASSERT_TRUE(requests.write(r.req));
    uvms::RequestAck ack;
    bool got = false;
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (!got && std::chrono::steady_clock::now() < until) {
      waker.waitFor(100ms, [&] { return acks.queued() > 0; });
      while (acks.pop(ack)) got = got || ack.request_id() == id;
    }
    ASSERT_TRUE(got) << "no ack for the bad " << r.field;
    EXPECT_FALSE(ack.accepted()) << r.field;
    EXPECT_EQ(std::string(ack.reason().c_str()).rfind(r.field + ":", 0), 0u)
        << r.field << ": " << ack.reason().c_str();
  }
  const json after = ctlJson({"list", "--json", "--timeout", "20"});
  EXPECT_EQ(after["revision"], before["revision"]) << "a bad request changed the schedule";
  EXPECT_EQ(after["disturbances"], before["disturbances"]);

  // A good request works, clear --id removes exactly it, a second clear is rejected (4).
  std::string out;
  ASSERT_EQ(ctl({"inject", "--axis", "pitch", "--shape", "sine", "--amplitude", "2", "--period",
                 "0.5", "--start", "5", "--duration", "3", "--timeout", "20"},
                out), 0) << out;
  ASSERT_NE(out.find("accepted: added id 2"), std::string::npos) << out;
  json listed = ctlJson({"list", "--json", "--timeout", "20"});
  ASSERT_EQ(listed["disturbances"].size(), 2u) << listed.dump();
  EXPECT_EQ(listed["disturbances"][1]["id"], 2);
  EXPECT_EQ(listed["disturbances"][1]["shape"], "sine");
  EXPECT_EQ(listed["disturbances"][1]["axis"], "pitch");
  EXPECT_DOUBLE_EQ(listed["disturbances"][1]["frequency_hz"].get<double>(), 2.0);
  EXPECT_EQ(listed["disturbances"][1]["start"], 5.0);
  EXPECT_EQ(listed["disturbances"][1]["duration"], 3.0);
  ASSERT_EQ(ctl({"clear", "--id", "2", "--timeout", "20"}, out), 0) << out;
  EXPECT_EQ(ctl({"clear", "--id", "2", "--timeout", "20"}, out), 4) << out;
  EXPECT_NE(out.find("rejected: disturbance_id"), std::string::npos) << out;
  listed = ctlJson({"list", "--json", "--timeout", "20"});
  EXPECT_EQ(listed["disturbances"], before["disturbances"]);
  EXPECT_EQ(listed["revision"].get<long>(), before["revision"].get<long>() + 2);

  EXPECT_EQ(stop(inj), 0) << slurp((dir_ / "disturbance.log").string());
  const json st = json::parse(slurp(stats + "/disturbance.stats.json"));
  EXPECT_EQ(st["requests_accepted"], 2);  // the good inject and its clear
  // Only the directly written bad requests and the second clear reached the injector.
  EXPECT_EQ(st["requests_rejected"].get<std::size_t>(), raw.size() + 1);
}

// ---------------------------------------------------------------------------------------

// The recording starts about 5 s (over 4096 steps) into the run: a recorder joining a
// running loop must start its window at the first step it sees, not at step 0
// (StepJoiner.RealtimeRecorderJoiningARunningLoop…), and `--duration` excludes discovery.
TEST_F(Operator, EachShapeReachesTheAppliedTopicAndThePlant) {
  const int domain = domainFor(1);
  setenv("UVMS_DDS_DOMAIN", std::to_string(domain).c_str(), 1);
  const double duration = 30.0;  // real time: the CLI steps below take ~10 s under load
  const std::string scen = scenario(duration, json::array());
  const fs::path run = dir_ / "run";
  Proc launch = spawn({UVMS_LAUNCH, "run", "--scenario", scen, "--out", run.string(), "--clock",
                       "realtime", "--mode-plan", "0:mpc", "--domain", std::to_string(domain),
                       "--timeout", "90"},
                      (dir_ / "launch.log").string());
  ASSERT_GT(launch.pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (!fs::exists(run / "stats/recorder.ready.matched") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(fs::exists(run / "stats/recorder.ready.matched")) << slurp((dir_ / "launch.log").string());

  // Every shape, one uvmsctl after the other, each starting "now". (Six at once, 400 ms
  // apart, lost one injector answer in 2 of ~10 runs under -j2 load: that uvmsctl never
  // discovered the injector within 45 s; not understood, docs/reliability.md.)
  const std::vector<std::vector<std::string>> shapes{
      // Long enough to be in the list below (the injector removes ended ones).
      // (20 s: the six injections one after the other took up to 9 s in a CI run.)
      // 100 N: within the 400 N X thrust, so MPC can hold against it and recover after.
      {"--axis", "x", "--shape", "step", "--amplitude", "100", "--duration", "20"},
      {"--axis", "z", "--shape", "sine", "--amplitude", "50", "--frequency", "2"},
      {"--axis", "pitch", "--shape", "square", "--amplitude", "20", "--period", "0.5"},
      {"--axis", "link", "--shape", "ramp", "--amplitude", "5", "--duration", "10"},
      {"--axis", "x", "--shape", "pulse", "--amplitude", "100", "--frequency", "4", "--width", "0.05"},
      {"--axis", "z", "--shape", "noise", "--amplitude", "5", "--seed", "42"},
  };
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    std::vector<std::string> args{UVMSCTL_EXE, "inject"};
    args.insert(args.end(), shapes[i].begin(), shapes[i].end());
    args.insert(args.end(), {"--timeout", "20"});
    const std::string log = (dir_ / ("inject_" + std::to_string(i) + ".out")).string();
    Proc p = spawn(args, log);
    const int rc = waitFor(p, 30.0);
    EXPECT_EQ(rc, 0) << shapes[i][3] << ": " << slurp(log);
    EXPECT_NE(slurp(log).find("accepted: added id"), std::string::npos) << slurp(log);
  }
  const json listed = ctlJson({"list", "--json", "--timeout", "20"});
  ASSERT_EQ(listed["disturbances"].size(), shapes.size()) << listed.dump();

  // While the loop runs: the applied topic by echo, discovery by topics, a CLI recording.
  const std::string rec_csv = (dir_ / "cli_record.csv").string();
  Proc rec = spawn({UVMSCTL_EXE, "record", "--out", rec_csv, "--duration", "2"}, (dir_ / "record.out").string());
  std::string out;
  ASSERT_EQ(ctl({"echo", "uvms/disturbance/applied", "--json", "--count", "50", "--timeout", "20"}, out), 0) << out;
  std::vector<json> echoed;
  for (std::size_t pos = 0, nl; (nl = out.find('\n', pos)) != std::string::npos; pos = nl + 1)
    echoed.push_back(json::parse(out.substr(pos, nl - pos)));
  EXPECT_EQ(echoed.size(), 50u);
  // 5 s of discovery: with ten participants on a loaded machine 2 s can miss some readers.
  const json topics = ctlJson({"topics", "--json", "--wait", "5"});
  EXPECT_EQ(waitFor(rec, 30.0), 0) << slurp((dir_ / "record.out").string());
  EXPECT_EQ(slurp((dir_ / "record.out").string()).find("from step 0 "), std::string::npos)
      << "the CLI recording was meant to join the running loop late";

  ASSERT_EQ(waitFor(launch, 120.0), 0) << slurp((dir_ / "launch.log").string());
  // The step and the ramp ended mid-run: the injector dropped them from its list.
  const json dstats = json::parse(slurp((run / "stats/disturbance.stats.json").string()));
  EXPECT_EQ(dstats["ended_removed"], 2) << dstats.dump();
  EXPECT_EQ(dstats["active_disturbances"], shapes.size() - 2) << dstats.dump();

  // The schedule as the injector holds it (ids ascending = its summation order).
  std::vector<uvms::sim::DisturbanceSpec> specs;
  for (const auto& e : listed["disturbances"]) {
    uvms::sim::DisturbanceSpec s;
    s.id = e["name"];
    ASSERT_TRUE(uvms::sim::parseAxis(e["axis"].get<std::string>(), s.axis));
    ASSERT_TRUE(uvms::sim::parseShape(e["shape"].get<std::string>(), s.shape));
    s.amplitude = e["amplitude"];
    s.frequency = e["frequency_hz"];
    s.phase = e["phase"];
    s.offset = e["offset"];
    s.start = e["start"];
    const double d = e["duration"];
    s.duration = d > 0.0 ? d : INFINITY;
    s.pulse_width = e["width"];
    s.seed = e["seed"];
    specs.push_back(s);
  }
  auto force = [&](double t) {
    uvms::sim::DisturbanceSchedule sched;
    for (const auto& s : specs) sched.add(s);
    return sched.at(t);
  };

  // (1) echo: the applied force of each echoed step is the schedule's value, bit for bit.
  for (const auto& e : echoed) {
    const auto f = force(e["t"].get<double>());
    for (int i = 0; i < 4; ++i) EXPECT_EQ(e["force"][i].get<double>(), f[i]) << e.dump();
  }

  // (2) the launcher's recording (DisturbanceApplied joined by step): every row equals the
  // schedule, except rows the realtime recorder had to close with held values.
  const auto rows = uvms::io::readCsv((run / "run.csv").string());
  const json rstats = json::parse(slurp((run / "stats/recorder.stats.json").string()));
  ASSERT_GT(rows.size(), 1000u);
  long mismatched = 0;
  std::vector<bool> seen(specs.size(), false);
  for (const auto& r : rows) {
    const auto f = force(r.t);
    if (f != r.disturbance) ++mismatched;
    for (std::size_t i = 0; i < specs.size(); ++i)
      if (specs[i].at(r.t) != 0.0 && f == r.disturbance) seen[i] = true;
  }
  EXPECT_LE(mismatched, rstats["incomplete_rows"].get<long>()) << rstats.dump();
  for (std::size_t i = 0; i < specs.size(); ++i)
    EXPECT_TRUE(seen[i]) << specs[i].id << " (" << uvms::sim::shapeName(specs[i].shape)
                         << ") never active in the recording";

  // (3) the plant responds: while the 100 N x step acts, the x tracking error is larger (in
  // the force's direction) than in the same span after the step ended (the other x
  // disturbance, the pulses, acts in both spans).
  double t_step = -1.0, step_len = 0.0;
  for (const auto& s : specs)
    if (s.shape == uvms::sim::DisturbanceShape::kStep) t_step = s.start, step_len = s.duration;
  ASSERT_GE(t_step, 0.0);
  double during_sum = 0.0, after_sum = 0.0, nd = 0.0, na = 0.0;
  for (const auto& r : rows) {
    const double e = r.q[0] - r.q_d[0];
    if (r.t >= t_step + 0.5 && r.t < t_step + step_len) during_sum += e, nd += 1.0;
    if (r.t >= t_step + step_len + 1.0 && r.t < t_step + step_len + 2.5) after_sum += e, na += 1.0;
  }
  ASSERT_GT(nd, 100.0);
  ASSERT_GT(na, 100.0);
  RecordProperty("x_error_during_step", std::to_string(during_sum / nd));
  RecordProperty("x_error_after_step", std::to_string(after_sum / na));
  EXPECT_GT(during_sum / nd, after_sum / na + 1e-4)
      << "x error during the step " << during_sum / nd << ", after it " << after_sum / na;

  // (4) topics saw the loop: the plant writes its state (read by fuzzy, mpc, recorder) and
  // its progress (reference, disturbance, supervisor), reliably.
  ASSERT_TRUE(topics.is_object());
  int state_topics = 0;
  for (const auto& t : topics["topics"]) {
    if (t["topic"] != "uvms/plant/state" && t["topic"] != "uvms/plant/progress") continue;
    ++state_topics;
    EXPECT_EQ(t["type"], "uvms::PlantState");
    ASSERT_EQ(t["writers"].size(), 1u) << t.dump();
    EXPECT_NE(t["writers"][0]["participant"].get<std::string>().find("plant"), std::string::npos);
    EXPECT_EQ(t["writers"][0]["qos"]["reliability"], "RELIABLE");
    EXPECT_GE(t["readers"].size(), 3u) << t.dump();
  }
  EXPECT_EQ(state_topics, 2) << topics.dump();

  // (5) uvmsctl record: the launcher's CSV format; its states equal the launcher's.
  const auto cli_rows = uvms::io::readCsv(rec_csv);
  ASSERT_GT(cli_rows.size(), 100u);
  std::ifstream head(rec_csv);
  std::string header;
  std::getline(head, header);
  EXPECT_EQ(header, uvms::io::csvHeader());
  std::map<long, const uvms::sim::Sample*> by_step;  // realtime rows may skip steps
  for (const auto& r : rows) by_step[r.step] = &r;
  long equal = 0, both = 0;
  for (const auto& c : cli_rows) {
    const auto it = by_step.find(c.step);
    if (it == by_step.end()) continue;
    ++both;
    const auto& r = *it->second;
    if (r.q == c.q && r.qd == c.qd) ++equal;
  }
  RecordProperty("record_rows_equal", std::to_string(equal) + "/" + std::to_string(both));
  // The plant state arrives for every step in both recordings (the other streams may miss
  // steps on a loaded machine, and both recorders then hold values): the states must agree.
  EXPECT_GE(equal, both * 9 / 10) << equal << " of " << both << " common steps equal";
}

}  // namespace
