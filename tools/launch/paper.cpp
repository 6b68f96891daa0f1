#include "paper.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>

#include <spdlog/spdlog.h>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/sim/paper.hpp>

#include "compare.hpp"

namespace uvms::launch {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

int runPaper(const PaperConfig& cfg) {
  const auto t0 = std::chrono::steady_clock::now();
  sim::Scenario scenario;
  try {
    scenario = config::loadScenarioFile(cfg.scenario);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kUsage;
  }
  if (!(cfg.switch_time > 0.0 && cfg.switch_time < scenario.duration)) {
    spdlog::error("--switch-time: must be inside (0, {}) s (got {})", scenario.duration, cfg.switch_time);
    return kUsage;
  }
  // Everything goes to a temp sibling, renamed to out only when every part succeeded;
  // a failed attempt is kept as <out>.failed for its logs.
  const fs::path out = fs::absolute(cfg.out);
  const fs::path tmp = out.string() + ".tmp-" + std::to_string(getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp / "inprocess", ec);
  if (ec) {
    spdlog::error("cannot create {}: {}", tmp.string(), ec.message());
    return kCannotStart;
  }
  auto fail = [&](int code) {
    const fs::path failed = out.string() + ".failed";
    std::error_code e2;
    fs::remove_all(failed, e2);
    fs::rename(tmp, failed, e2);
    spdlog::error("paper run failed (exit {}); its folder is kept at {}", code, failed.string());
    return code;
  };

  // --- in-process: exactly as uvms-sim paper, plus the switch run.
  const sim::ModePlan switch_plan{{sim::ModeSwitch{0.0, sim::Mode::kMpc},
                                   sim::ModeSwitch{cfg.switch_time, sim::Mode::kRmpf}}};
  sim::PaperReport report;
  try {
    io::CsvWriter mpc_csv((tmp / "inprocess/mpc.csv").string());
    io::CsvWriter rmpf_csv((tmp / "inprocess/rmpf.csv").string());
    report = sim::runPaperReport(scenario, !cfg.no_robustness, &mpc_csv, &rmpf_csv);
    mpc_csv.commit();
    rmpf_csv.commit();
    io::CsvWriter switch_csv((tmp / "inprocess/switch.csv").string());
    sim::runInProcess(scenario, switch_plan, switch_csv);
    switch_csv.commit();
  } catch (const std::exception& e) {
    spdlog::error("in-process runs: {}", e.what());
    return fail(kServiceFailed);
  }
  for (const std::string& line : io::reportLines(scenario, report)) spdlog::info("{}", line);
  spdlog::info("in-process runs done in {:.1f} s", since(t0));

  // --- distributed lockstep runs, one domain each so nothing from one run reaches the next.
  struct Plan {
    const char* name;
    std::string plan;
  };
  const std::vector<Plan> plans = {{"mpc", "0:mpc"},
                                   {"rmpf", "0:rmpf"},
                                   {"switch", "0:mpc," + fmt(cfg.switch_time) + ":rmpf"}};
  int base_domain = 0;
  try {
    base_domain = runDomain(cfg.base.domain);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kUsage;
  }
  json distributed = json::object();
  json diffs = json::object();
  double worst = 0.0;
  std::vector<sim::Sample> switch_rows;
  for (std::size_t i = 0; i < plans.size(); ++i) {
    RunConfig rc = cfg.base;
    rc.scenario = cfg.scenario;
    rc.out = (tmp / "runs" / plans[i].name).string();
    rc.clock = "lockstep";
    rc.mode_plan = plans[i].plan;
    rc.domain = (base_domain + static_cast<int>(i)) % 233;
    if (rc.run_id.empty()) rc.run_id = std::string("paper-") + plans[i].name + "-" + std::to_string(getpid());
    else rc.run_id += std::string("-") + plans[i].name;
    const auto tr = std::chrono::steady_clock::now();
    spdlog::info("distributed run '{}' (plan {})", plans[i].name, plans[i].plan);
    json run_report;
    const int code = runDistributed(rc, &run_report);
    distributed[plans[i].name] = {{"exit_code", code},
                                  {"wall_seconds", since(tr)},
                                  {"domain", rc.domain},
                                  {"mode_plan", plans[i].plan}};
    if (code != kOk || run_report["interrupted"] == true) {
      spdlog::error("distributed run '{}' failed (exit {}); logs in {}/logs", plans[i].name, code,
                    rc.out);
      return fail(code == kOk ? kServiceFailed : code);
    }
    const fs::path csv = tmp / (std::string(plans[i].name) + ".csv");
    fs::rename(fs::path(rc.out) / "run.csv", csv, ec);
    if (ec) {
      spdlog::error("run '{}' left no run.csv: {}", plans[i].name, ec.message());
      return fail(kServiceFailed);
    }
    try {
      std::vector<sim::Sample> dist_rows = io::readCsv(csv.string());
      const std::vector<sim::Sample> ref_rows =
          io::readCsv((tmp / "inprocess" / (std::string(plans[i].name) + ".csv")).string());
      json cmp = compareRuns(dist_rows, ref_rows);
      const double d = maxAbsDiff(cmp);
      worst = std::max(worst, d);
      spdlog::info("run '{}': {} rows, max |distributed - in-process| = {:.3g} in {:.1f} s",
                   plans[i].name, dist_rows.size(), d, since(tr));
      diffs[plans[i].name] = cmp;
      if (std::string(plans[i].name) == "switch") switch_rows = std::move(dist_rows);
    } catch (const std::exception& e) {
      spdlog::error("comparing run '{}': {}", plans[i].name, e.what());
      return fail(kServiceFailed);
    }
  }

  // --- summary: the in-process summary, plus the switch run and the comparison.
  json summary = io::summaryJson(scenario, report);
  sim::MetricsAccumulator acc(sim::metricsWindows(scenario));
  for (const auto& s : switch_rows) acc.consume(s);
  summary["runs"]["switch"] = io::metricsJson(acc.result());
  summary["runs"]["switch"]["mode_plan"] = plans[2].plan;
  summary["lockstep_vs_inprocess_max_abs_diff"] = {
      {"max", std::isfinite(worst) ? json(worst) : json(nullptr)}, {"per_run", diffs}};
  summary["switch"] = switchTransient(switch_rows, scenario.dt, scenario.blend_time);
  summary["distributed"] = distributed;
  try {
    io::writeFileAtomic((tmp / "summary.json").string(), summary.dump(2) + "\n");
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return fail(kServiceFailed);
  }
  // Swap in: the old folder goes only now.
  const fs::path old = out.string() + ".old-" + std::to_string(getpid());
  if (fs::exists(out)) fs::rename(out, old, ec);
  fs::rename(tmp, out, ec);
  if (ec) {
    spdlog::error("cannot rename {} to {}: {}", tmp.string(), out.string(), ec.message());
    return kServiceFailed;
  }
  fs::remove_all(old, ec);
  spdlog::info("wrote {} in {:.1f} s: max |distributed - in-process| = {:.3g}", out.string(),
               since(t0), worst);
  return kOk;
}

}  // namespace uvms::launch
