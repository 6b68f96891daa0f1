// uvms-launch: starts the recorder and the six services of a distributed run as separate
// processes, watches them, stops them cleanly and checks nothing is left behind
// (docs/launch.md). `run` is one run; `paper` the in-process + distributed comparison.
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "compare_command.hpp"
#include "paper.hpp"
#include "process.hpp"
#include "run.hpp"
#include "vehicles.hpp"

namespace {

void addCommon(CLI::App* cmd, uvms::launch::RunConfig& rc, std::vector<std::string>& late) {
  cmd->add_option("--qos", rc.qos,
                  "Fast DDS XML files for every process, comma-separated (UVMS_QOS_FILES; default "
                  "config/qos/endpoints.xml,shm_udp.xml; endpoints.xml is added from the first file's "
                  "folder when not listed)");
  cmd->add_option("--late", late, "SERVICE:SECONDS: start that service this late (repeatable)");
  cmd->add_option("--restart", rc.restart,
                  "SERVICE=restart|stop: real time, what a crash of SERVICE does (repeatable; default: "
                  "restart all but plant and recorder, with back-off 0.5 s doubling to 8 s, at most 5 times)");
  cmd->add_option("--timeout", rc.timeout_s, "Stop everything after S seconds (exit 4); 0 = none")
      ->check(CLI::Range(0.0, 86400.0));
  cmd->add_option("--grace", rc.grace_s, "Seconds between SIGTERM and SIGKILL")
      ->check(CLI::Range(0.1, 600.0))
      ->capture_default_str();
  cmd->add_option("--vehicle-id", rc.vehicle_id, "Vehicle id of every service");
  cmd->add_option("--domain", rc.domain, "DDS domain (default $UVMS_DDS_DOMAIN, else from the pid)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--run-id", rc.run_id, "Run tag (default <out name>-<pid>)");
  cmd->add_option("--log-level", rc.log_level, "trace|debug|info|warn|error (every process)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  cmd->add_option("--bin-dir", rc.bin_dir, "Where the uvms-* executables are (default: next to uvms-launch)");
  cmd->add_option("--rt-priority", rc.rt_priority,
                  "SCHED_FIFO priority of every service, 1..99 (0 = default; a warning if not permitted)")
      ->check(CLI::Range(0, 99));
  cmd->add_option("--cpu-affinity", rc.cpu_affinity, "CPU list of every service, e.g. 1 or 0-1");
  cmd->add_option("--offpath-nice", rc.offpath_nice,
                  "nice 0..19 of the services off the critical path (reference, disturbance, supervisor, "
                  "recorder); default 0")
      ->check(CLI::Range(0, 19));
  cmd->add_option("--security", rc.security_dir,
                  "DDS Security credentials folder (tools/security/gen-credentials) for every "
                  "process (UVMS_DDS_SECURITY_DIR; docs/security.md)");
  cmd->add_option("--progress", rc.progress,
                  "Status line (sim time, real-time factor, mode) on stderr: auto = only on a "
                  "terminal")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
  cmd->add_option("--stall-timeout", rc.stall_s,
                  "A run with no new recorded step (start-up included) for S seconds has "
                  "stalled: stop it (exit 6); 0 = never")
      ->check(CLI::Range(0.0, 86400.0));
  cmd->add_option("--retries", rc.retries,
                  "Lockstep: after a stall or a failed process, start the whole run again, up "
                  "to N times (each failed attempt kept in OUT/attempt-K/)")
      ->check(CLI::Range(0, 20));
}

}  // namespace

int main(int argc, char** argv) {
  uvms::launch::blockSignals();  // before anything: SIGINT/SIGTERM/SIGCHLD are waited for
  CLI::App app{"uvms-launch: run the distributed UVMS control system"};
  app.require_subcommand(1);

  uvms::launch::RunConfig rc;
  std::vector<std::string> late;
  CLI::App* run = app.add_subcommand("run", "One distributed run (recorder + six services)");
  run->add_option("--scenario", rc.scenario, "Scenario JSON")->required()->check(CLI::ExistingFile);
  run->add_option("--out", rc.out, "Run folder: run.csv, launch.json, logs/, stats/")->required();
  run->add_option("--clock", rc.clock, "lockstep|realtime (default: scenario, else lockstep)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  run->add_option("--rate-hz", rc.rate_hz, "Realtime loop rate")->check(CLI::Range(1.0, 100000.0));
  run->add_option("--pace", rc.pace,
                  "Lockstep: at most R simulated seconds per wall second, e.g. 1 = no faster "
                  "than real time, so an operator can act during the run (0 = unpaced)")
      ->check(CLI::Range(0.0, 1e6));
  run->add_option("--mode-plan", rc.mode_plan, "TIME:MODE,... e.g. 0:mpc,10:rmpf (default: scenario's)");
  run->add_option("--record-duration", rc.recorder_duration_s,
                  "Realtime: the recorder stops after S wall seconds (default: at the final state)");
  run->add_option("--vehicles", rc.vehicles,
                  "N vehicles in the domain (ids --vehicle-id ..+N-1), each process serving all of them "
                  "(--hosting); each vehicle's files in DIR/vehicle-<id>/")
      ->check(CLI::Range(1, 256));
  run->add_option("--hosting", rc.hosting,
                  "With --vehicles: shared (default) = seven processes in all, each serving every "
                  "vehicle with one event loop, logs in DIR/logs/; per-vehicle = seven processes "
                  "per vehicle, each vehicle a run in DIR/vehicle-<id>/")
      ->check(CLI::IsMember({"per-vehicle", "shared"}))
      ->capture_default_str();
  run->add_option("--vehicles-per-process", rc.vehicles_per_process,
                  "With --hosting shared: at most K vehicles per process, seven processes per "
                  "group of K, each group a run in DIR/vehicles-<first>-<last>/ (0 = all in one)")
      ->check(CLI::Range(0, 256));
  run->add_option("--fleet-size", rc.fleet_size,
                  "This run is one vehicle of a fleet of N in the domain (set by --vehicles)")
      ->check(CLI::Range(1, 256));
  addCommon(run, rc, late);

  uvms::launch::PaperConfig pc;
  std::vector<std::string> paper_late;
  CLI::App* paper = app.add_subcommand("paper", "In-process + distributed paper comparison");
  paper->add_option("--scenario", pc.scenario, "Scenario JSON")->capture_default_str()->check(CLI::ExistingFile);
  paper->add_option("--out", pc.out, "Output folder (replaced only on success)")->capture_default_str();
  paper->add_flag("--no-robustness", pc.no_robustness, "Skip the in-process robustness variants");
  paper->add_option("--switch-time", pc.switch_time, "Switch run: MPC until this time, then RMPF [s]")
      ->capture_default_str();
  addCommon(paper, pc.base, paper_late);

  uvms::launch::CompareConfig cc;
  CLI::App* compare = app.add_subcommand(
      "compare", "A recording made elsewhere (containers, other hosts) vs the in-process run");
  compare->add_option("--scenario", cc.scenario, "Scenario JSON the recording ran")
      ->required()
      ->check(CLI::ExistingFile);
  compare->add_option("--csv", cc.csv, "The recording (uvms-recorder --csv)")->required()->check(CLI::ExistingFile);
  compare->add_option("--mode-plan", cc.mode_plan, "TIME:MODE,... as for run (default: scenario's)");
  compare->add_option("--tolerance", cc.tolerance, "Largest |recorded - in-process| accepted")
      ->check(CLI::Range(0.0, 1e300))
      ->capture_default_str();
  compare->add_option("--out", cc.out, "Also write the comparison JSON to this file");
  compare->add_option("--inprocess-csv", cc.inprocess_csv, "Also write the in-process run here");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "uvms-launch: %s (see uvms-launch --help)\n", e.what());
    return uvms::launch::kUsage;
  }
  spdlog::set_pattern("[%H:%M:%S.%e] [launch] [%^%l%$] %v");
  try {
    for (const auto& l : late) rc.late.push_back(uvms::launch::parseLate(l));
    for (const auto& l : paper_late) pc.base.late.push_back(uvms::launch::parseLate(l));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-launch: %s\n", e.what());
    return uvms::launch::kUsage;
  }
  const std::string& level = *run ? rc.log_level : pc.base.log_level;
  if (!level.empty()) spdlog::set_level(spdlog::level::from_str(level));
  try {
    if (*compare) return uvms::launch::runCompare(cc);
    if (*run && rc.vehicles_per_process > 0 && rc.hosting != "shared") {
      std::fprintf(stderr, "uvms-launch: --vehicles-per-process: only with --hosting shared\n");
      return uvms::launch::kUsage;
    }
    const bool grouped = rc.hosting == "shared" && rc.vehicles_per_process > 0 &&
                         rc.vehicles_per_process < rc.vehicles;
    if (*run && rc.vehicles > 1 && (rc.hosting == "per-vehicle" || grouped))
      return uvms::launch::runVehicles(rc);
    if (*run) return uvms::launch::runDistributed(rc);
    return uvms::launch::runPaper(pc);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-launch: error: %s\n", e.what());
    return uvms::launch::kServiceFailed;
  }
}
