#pragma once
/// @file One distributed run: the recorder and the six services of one vehicle, started,
/// watched and stopped together; a launch.json report and a leftover-SHM check.
#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace uvms::launch {

/// Exit codes of uvms-launch (docs/launch.md).
enum ExitCode {
  kOk = 0,
  kServiceFailed = 1,  ///< a process exited non-zero, was killed, or had to be SIGKILLed
  kUsage = 2,          ///< bad arguments or configuration
  kCannotStart = 3,    ///< an executable is missing or could not be spawned
  kTimeout = 4,        ///< --timeout passed before the run ended
  kShmLeftover = 5,    ///< everything exited 0 but Fast DDS SHM files were left behind
  kStalled = 6,        ///< --stall-timeout: no new step recorded for that long
};

struct LateStart {
  std::string service;
  double seconds = 0.0;
};

struct RunConfig {
  std::string scenario;        ///< scenario JSON given by the user
  std::string out;             ///< run folder (logs/, stats/, run.csv, launch.json)
  std::string clock;           ///< "lockstep" | "realtime" ("" = scenario, else lockstep)
  double rate_hz = 1000.0;
  std::string mode_plan;       ///< "0:mpc,10:rmpf" ("" = the scenario's plan)
  std::string profile;         ///< Fast DDS XML profiles ("" = default)
  std::vector<LateStart> late;
  double timeout_s = 0.0;      ///< 0 = none
  double grace_s = 2.0;        ///< SIGTERM -> SIGKILL grace
  std::uint32_t vehicle_id = 0;
  int domain = -1;             ///< -1: $UVMS_DDS_DOMAIN, else derived from the pid
  std::string run_id;
  std::string log_level;
  std::string bin_dir;         ///< where uvms-* live ("" = next to uvms-launch)
  double recorder_duration_s = 0.0;  ///< realtime: recorder --duration (0 = until final state)
  int vehicles = 1;            ///< --vehicles: vehicles in the domain (see hosting)
  /// --hosting: "per-vehicle" = one set of seven processes per vehicle (runVehicles), or
  /// "shared" = seven processes in all, each serving every vehicle (a thread per vehicle;
  /// runDistributed with vehicles > 1). docs/performance.md, "Several vehicles".
  std::string hosting = "per-vehicle";
  /// --vehicles-per-process K (shared hosting): groups of at most K vehicles, seven
  /// processes per group (0 = all N in one group). Why: Fast DDS 2.9 hands every received
  /// DATA and HEARTBEAT to each reader of the receiving participant in turn
  /// (StatefulReader::acceptMsgFrom under that reader's lock), so a message costs O(readers
  /// of the participant) = O(K); docs/performance.md, "Several vehicles".
  int vehicles_per_process = 0;
  int fleet_size = 1;          ///< --fleet-size: this run is one of that many vehicles in the domain
  int rt_priority = 0;         ///< --rt-priority for every service (0 = default scheduler)
  std::string cpu_affinity;    ///< --cpu-affinity for every service ("" = all CPUs)
  std::string security_dir;    ///< --security: DDS Security credentials for every process
  std::string progress = "auto";  ///< --progress: status line on stderr (auto: on a terminal)
  double stall_s = 0.0;        ///< --stall-timeout: no new recorded step for S s = stalled (0 = off)
  int retries = 0;             ///< --retries: lockstep: start the whole run again after a stall or a failed process
  double pace = 0.0;           ///< --pace: lockstep: at most R simulated s per wall s (0 = unpaced)
};

/// The six services in start order (the plant last: it starts the loop).
const std::vector<std::string>& serviceNames();

/// "0:mpc,10:rmpf" -> JSON mode_plan array. Throws std::invalid_argument with one line.
nlohmann::json parseModePlan(const std::string& plan);
/// "mpc:2" -> LateStart. Throws std::invalid_argument.
LateStart parseLate(const std::string& text);

/// Runs it; returns an ExitCode. `stop` set by the caller's signal handling is not used:
/// the run watches SIGINT/SIGTERM itself (blockSignals must have been called).
/// With config.retries > 0 (lockstep only: a new attempt gives the same result) a stalled
/// or failed attempt is stopped, its files moved to <out>/attempt-<k>/, and the whole run
/// started again; the report lists every attempt.
int runDistributed(const RunConfig& config, nlohmann::json* report = nullptr);

/// Directory of the running executable.
std::string selfDir();

/// v as a command-line argument that parses back to the same double (std::to_string
/// keeps 6 decimals: a --pace of 1e-7 would reach the plant as 0, unpaced).
std::string exactNumber(double v);

}  // namespace uvms::launch
