// uvms-sim: runs the paper comparison (MPC vs RMPF and the robustness variants) in one
// process and writes mpc.csv, rmpf.csv and summary.json into an output folder atomically.
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/sim/paper.hpp>

namespace {

constexpr int kUsageError = 2;
constexpr int kRuntimeError = 1;

struct PaperOptions {
  std::string scenario = "config/paper.json";
  std::string out = "out/paper";
  bool no_robustness = false;
  std::string log_level = "info";
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int runPaper(const PaperOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const uvms::sim::Scenario scenario = uvms::config::loadScenarioFile(opt.scenario);
  spdlog::info("scenario '{}' from {}: {} s at dt {} s ({} steps), {} disturbances",
               scenario.name, opt.scenario, scenario.duration, scenario.dt, scenario.steps(),
               scenario.disturbances.size());

  uvms::io::OutputDir dir(opt.out);
  uvms::io::CsvWriter mpc_csv(dir.file("mpc.csv"));
  uvms::io::CsvWriter rmpf_csv(dir.file("rmpf.csv"));
  const uvms::sim::PaperReport report =
      uvms::sim::runPaperReport(scenario, !opt.no_robustness, &mpc_csv, &rmpf_csv);
  mpc_csv.commit();
  rmpf_csv.commit();
  for (const std::string& line : uvms::io::reportLines(scenario, report)) spdlog::info("{}", line);
  uvms::io::writeFileAtomic(dir.file("summary.json"),
                            uvms::io::summaryJson(scenario, report).dump(2) + "\n");
  dir.commit();
  spdlog::info("wrote {}/{{mpc.csv, rmpf.csv, summary.json}} in {:.2f} s", opt.out,
               secondsSince(t0));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"uvms-sim: in-process UVMS simulation (MPC vs RMPF)"};
  app.require_subcommand(1);
  PaperOptions paper;
  CLI::App* cmd = app.add_subcommand("paper", "Run the paper comparison and write its outputs");
  cmd->add_option("--scenario", paper.scenario, "Scenario JSON file")->capture_default_str();
  cmd->add_option("--out", paper.out, "Output folder (replaced only on success)")
      ->capture_default_str();
  cmd->add_flag("--no-robustness", paper.no_robustness, "Skip the sweep, the robustness table and the Monte-Carlo sets");
  cmd->add_option("--log-level", paper.log_level, "Log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "uvms-sim: %s (see uvms-sim --help)\n", e.what());
    return kUsageError;
  }

  spdlog::set_level(spdlog::level::from_str(paper.log_level));
  try {
    return runPaper(paper);
  } catch (const uvms::config::ConfigError& e) {
    std::fprintf(stderr, "uvms-sim: %s\n", e.what());
    return kUsageError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-sim: error: %s\n", e.what());
    return kRuntimeError;
  }
}
