// Rejections reported where an operator looks: a real-time run of the whole loop (real
// processes over DDS) with the hostile publisher (hostile.cpp) sending 10 000 bad samples on
// each input topic (1 250 rounds of 8 kinds). Criteria, fixed before the first run:
//  - each service's LoopStats on the wire carries what its stats file counts: the total
//    rejected and each reason equal to the file's sums (its final LoopStats, written just
//    before the file, after the flood);
//  - the supervisor's HealthStatus, read by `uvmsctl status --json` after the flood, has a
//    `rejected` per service, mpc's at least 1 000 and no more than its final count; the text
//    status shows the column within 100 columns;
//  - mpc's log names the hostile writers' GUID in few lines (at most 4 per hostile writer
//    it reads: one line when a burst opens, one summary when it ends), never one per sample,
//    and the summaries of every burst in the log add up to every sample mpc refused.
#include <gtest/gtest.h>

#include <regex>

#include "harness.hpp"
#include <uvms/testing/domains.hpp>

namespace uvms::reliability_test {
namespace {

constexpr double kDuration = 20.0;
constexpr double kDt = 0.004;
constexpr std::uint64_t kRounds = 1250;  // x 8 kinds = 10 000 bad samples per topic

// Every LoopStats sample a reader in the default partition sees, the newest per service.
class StatsWatch {
 public:
  explicit StatsWatch(std::uint32_t domain) {
    participant_ = watchParticipant(domain, "stats_watch");
    reader_ = std::make_unique<runtime::Reader<::uvms::LoopStats>>(*participant_, runtime::kLoopStatsTopic,
                                                                   runtime::ReaderOptions{4096, &waker_});
    thread_ = std::thread([this] {
      ::uvms::LoopStats s;
      while (!stop_) {
        while (reader_->pop(s)) {
          std::lock_guard<std::mutex> l(m_);
          newest_[s.service().c_str()] = s;
        }
        waker_.waitFor(std::chrono::milliseconds(50), [] { return false; });
      }
    });
  }
  ~StatsWatch() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::map<std::string, ::uvms::LoopStats> newest() const {
    std::lock_guard<std::mutex> l(m_);
    return newest_;
  }

 private:
  std::unique_ptr<runtime::Participant> participant_;
  runtime::Waker waker_;
  std::unique_ptr<runtime::Reader<::uvms::LoopStats>> reader_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex m_;
  std::map<std::string, ::uvms::LoopStats> newest_;
};

// The stats file's refusals summed over topics, by reason ("total" too).
std::map<std::string, std::uint64_t> fileRejections(const nlohmann::json& stats) {
  std::map<std::string, std::uint64_t> out;
  if (!stats.is_object() || !stats.contains("rejected")) return out;
  for (const auto& [topic, reasons] : stats.at("rejected").items())
    for (const auto& [reason, n] : reasons.items()) {
      out[reason] += n.get<std::uint64_t>();
      out["total"] += n.get<std::uint64_t>();
    }
  return out;
}

std::string lastJsonLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && line[0] == '{') last = line;
  return last;
}

TEST(RefusalReport, AFloodsRejectionsAreInLoopStatsHealthStatusAndAFewLogLinesNamingTheWriter) {
  const std::uint32_t domain = uvms::testing::domain(0);
  LoopRun run = makeRun("refusal_report", domain, "realtime", kDuration, kDt);
  StatsWatch watch(domain);
  std::map<std::string, std::unique_ptr<Child>> kids;
  const char* const services[] = {"reference", "disturbance", "supervisor", "fuzzy", "mpc", "recorder"};
  for (const char* s : services) kids[s] = run.start(s);
  kids["plant"] = run.start("plant");
  // 1 250 rounds in 5 s from step 250 (1 s into the run).
  Child hostile(UVMS_HOSTILE_EXE,
                {"--domain", std::to_string(domain), "--vehicle-id", "0", "--per-kind", std::to_string(kRounds),
                 "--rounds-per-s", "250", "--start-step", "250", "--dt", std::to_string(kDt), "--report",
                 run.dir + "/hostile.json"},
                run.dir + "/hostile.log");
  EXPECT_EQ(hostile.waitExit(std::chrono::seconds(static_cast<int>(kDuration) + 30)), 0);
  const nlohmann::json sent = readJson(run.dir + "/hostile.json");
  ASSERT_TRUE(sent.is_object()) << "no report from the hostile publisher";
  const std::string prefix = sent.at("guid_prefix").get<std::string>();
  std::this_thread::sleep_for(3s);  // LoopStats at 1 Hz, HealthStatus at 4 Hz

  // The health an operator sees after the flood.
  const std::string json_out = run.dir + "/uvmsctl_status.json";
  Child ctl(UVMS_CTL, {"--domain", std::to_string(domain), "status", "--json", "--timeout", "5"}, json_out);
  EXPECT_EQ(ctl.waitExit(15s), 0);
  const nlohmann::json status = nlohmann::json::parse(lastJsonLine(json_out), nullptr, false);
  ASSERT_TRUE(status.is_object()) << "uvmsctl status printed no JSON (see " << json_out << ")";
  std::map<std::string, std::uint64_t> health_rejected;
  for (const auto& s : status.at("health").at("services"))
    health_rejected[s.at("service").get<std::string>()] = s.at("rejected").get<std::uint64_t>();
  std::printf("REPORT HealthStatus rejected after the flood: %s\n", nlohmann::json(health_rejected).dump().c_str());
  EXPECT_GE(health_rejected["mpc"], 1000u);
  EXPECT_GT(health_rejected["fuzzy"], 0u);
  EXPECT_GT(health_rejected["plant"], 0u);
  const std::string text_out = run.dir + "/uvmsctl_status.txt";
  Child text(UVMS_CTL, {"--domain", std::to_string(domain), "status", "--timeout", "5"}, text_out);
  EXPECT_EQ(text.waitExit(15s), 0);
  {
    std::ifstream in(text_out);
    std::string line;
    bool header = false;
    while (std::getline(in, line)) {
      EXPECT_LE(line.size(), 100u) << line;
      if (line.find("loop") != std::string::npos && line.find("rejected") != std::string::npos) header = true;
    }
    EXPECT_TRUE(header) << "no rejected column in " << text_out;
  }

  EXPECT_EQ(kids["plant"]->waitExit(std::chrono::seconds(static_cast<int>(kDuration) + 60)), 0);
  for (const char* s : services) EXPECT_EQ(kids[s]->waitExit(30s), 0) << s;
  std::this_thread::sleep_for(1s);
  const auto wire = watch.newest();

  // LoopStats == the stats file, service by service.
  for (const char* s : {"plant", "reference", "disturbance", "supervisor", "fuzzy", "mpc", "recorder"}) {
    const nlohmann::json st = run.stats(s);
    ASSERT_TRUE(st.is_object()) << s;
    auto file = fileRejections(st);
    ASSERT_TRUE(wire.count(s)) << "no LoopStats from " << s;
    const ::uvms::LoopStats& w = wire.at(s);
    std::printf("REPORT %s: LoopStats rejected %llu (wrong_vehicle %llu), stats file %s\n", s,
                static_cast<unsigned long long>(w.rejected()),
                static_cast<unsigned long long>(w.rejected_wrong_vehicle()), st.at("rejected").dump().c_str());
    EXPECT_EQ(w.rejected(), file["total"] + w.rejected_wrong_vehicle()) << s;
    EXPECT_EQ(w.rejected_non_finite(), file["non_finite"]) << s;
    EXPECT_EQ(w.rejected_out_of_range(), file["out_of_range"]) << s;
    EXPECT_EQ(w.rejected_out_of_window(), file["out_of_window"]) << s;
    EXPECT_EQ(w.rejected_stale(), file["stale"]) << s;
    EXPECT_EQ(w.rejected_duplicate(), file["duplicate"]) << s;
    EXPECT_EQ(w.rejected_not_monotone(), file["not_monotone"]) << s;
    EXPECT_LE(w.rejected_wrong_vehicle(), st.value("foreign_vehicle", std::uint64_t{0})) << s;
    if (health_rejected.count(s)) {
      EXPECT_LE(health_rejected[s], w.rejected()) << s;
    }
  }
  const ::uvms::LoopStats& mpc = wire.at("mpc");
  EXPECT_GT(mpc.rejected_non_finite(), 0u);
  EXPECT_GT(mpc.rejected_out_of_range(), 0u);
  EXPECT_GT(mpc.rejected_out_of_window(), 0u);
  EXPECT_GT(mpc.rejected_wrong_vehicle(), 0u);  // the "vehicle" kind, inside vehicle 0's partitions

  // mpc's log: few lines naming the hostile writers, and every refusal in one summary.
  std::ifstream log(run.dir + "/mpc.log");
  std::string line;
  std::size_t naming = 0, opened = 0, summaries = 0;
  std::uint64_t summed = 0;
  const std::regex count(R"(: (\d+) samples? refused over)");
  while (std::getline(log, line)) {
    std::smatch m;
    const bool summary = std::regex_search(line, m, count) && line.find("burst over") != std::string::npos;
    if (summary) {
      ++summaries;
      summed += std::stoull(m[1].str());
    }
    if (line.find("refused a ") != std::string::npos) ++opened;
    if (line.find(prefix) != std::string::npos) {
      ++naming;
      std::printf("REPORT mpc log: %s\n", line.c_str());
    }
  }
  std::printf("REPORT mpc log: %zu lines name the hostile participant %s; %zu bursts opened, %zu summaries "
              "adding up to %llu refusals\n",
              naming, prefix.c_str(), opened, summaries, static_cast<unsigned long long>(summed));
  EXPECT_GE(naming, 2u);
  EXPECT_LE(naming, 4u * 4u);  // mpc reads 4 of the hostile's topics
  EXPECT_EQ(opened, summaries);
  EXPECT_EQ(summed, mpc.rejected());
  EXPECT_GE(mpc.rejected(), 10000u) << "the flood hardly reached mpc: nothing much tested";
}

}  // namespace
}  // namespace uvms::reliability_test
