#include "compare_command.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/sim/runner.hpp>

#include "compare.hpp"
#include "run.hpp"

namespace uvms::launch {

using nlohmann::json;

namespace {

// Keeps the in-process samples in memory (the recording is read back from its %.17g CSV,
// which gives the same doubles, so nothing is lost by not going through a file).
class VectorSink final : public sim::SampleSink {
 public:
  void consume(const sim::Sample& s) override { rows.push_back(s); }
  std::vector<sim::Sample> rows;
};

}  // namespace

int runCompare(const CompareConfig& cfg) {
  // --- everything checked before the in-process run.
  sim::Scenario scenario;
  try {
    std::ifstream in(cfg.scenario);
    if (!in) throw std::invalid_argument("cannot open " + cfg.scenario);
    std::stringstream text;
    text << in.rdbuf();
    json j = json::parse(text.str(), nullptr, false);
    if (j.is_discarded() || !j.is_object()) throw std::invalid_argument(cfg.scenario + ": not a JSON object");
    // The same override `run --mode-plan` applies, so the two runs get the same plan.
    if (!cfg.mode_plan.empty()) j["mode_plan"] = parseModePlan(cfg.mode_plan);
    scenario = config::parseScenario(j.dump(), cfg.scenario);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-launch compare: %s\n", e.what());
    return kUsage;
  }
  std::vector<sim::Sample> recorded;
  try {
    recorded = io::readCsv(cfg.csv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-launch compare: recording %s: %s\n", cfg.csv.c_str(), e.what());
    return kUsage;
  }

  VectorSink inprocess;
  try {
    sim::runInProcess(scenario, scenario.mode_plan, inprocess);
    if (!cfg.inprocess_csv.empty()) {
      io::CsvWriter w(cfg.inprocess_csv);
      for (const auto& s : inprocess.rows) w.consume(s);
      w.commit();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-launch compare: in-process run: %s\n", e.what());
    return kUsage;
  }

  json cmp = compareRuns(recorded, inprocess.rows);
  const double worst = maxAbsDiff(cmp);
  const bool equal = worst <= cfg.tolerance && cmp.at("mode_mismatches").get<long>() == 0;
  cmp["tolerance"] = cfg.tolerance;
  cmp["equal"] = equal;
  cmp["scenario"] = cfg.scenario;
  cmp["recording"] = cfg.csv;
  const std::string text = cmp.dump(2) + "\n";
  if (!cfg.out.empty()) {
    try {
      io::writeFileAtomic(cfg.out, text);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "uvms-launch compare: %s\n", e.what());
      return kServiceFailed;
    }
  }
  std::fputs(text.c_str(), stdout);
  return equal ? kOk : kServiceFailed;
}

}  // namespace uvms::launch
