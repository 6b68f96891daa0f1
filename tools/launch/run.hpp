#pragma once
/// @file One distributed run: the recorder and the six services of one vehicle, started,
/// watched and stopped together; a launch.json report and a leftover-SHM check.
#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/runtime/exit_codes.hpp>

namespace uvms::launch {

/// Exit codes of uvms-launch: the one table of runtime/exit_codes.hpp (docs/launch.md).
enum ExitCode {
  kOk = runtime::kExitOk,
  kServiceFailed = runtime::kExitFailed,  ///< a process exited non-zero, was killed, or needed SIGKILL
  kUsage = runtime::kExitUsage,            ///< bad arguments or configuration
  kCannotStart = runtime::kExitCannotStart,  ///< an executable is missing or could not be spawned
  kTimeout = runtime::kExitTimeout,        ///< --timeout passed before the run ended
  kShmLeftover = runtime::kExitShmLeftover,  ///< everything exited 0 but SHM files were left behind
  kStalled = runtime::kExitStalled,        ///< --stall-timeout: no new step recorded for that long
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
  std::string qos;             ///< --qos: Fast DDS XML files, comma-separated ("" = the default)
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
  /// --hosting: "shared" = seven processes in all, each serving every vehicle with one
  /// event loop (runDistributed with vehicles > 1; the normal way to serve a fleet), or
  /// "per-vehicle" = one set of seven processes per vehicle (runVehicles), so a vehicle's
  /// processes can fail, restart or live on other hosts on their own.
  std::string hosting = "shared";
  /// --vehicles-per-process K (shared hosting): groups of at most K vehicles, seven
  /// processes per group (0 = all N in one group).
  int vehicles_per_process = 0;
  int fleet_size = 1;          ///< --fleet-size: this run is one of that many vehicles in the domain
  int rt_priority = 0;         ///< --rt-priority for every service (0 = default scheduler)
  int offpath_nice = 0;        ///< --offpath-nice for every service (applied off the critical path)
  std::string cpu_affinity;    ///< --cpu-affinity for every service ("" = all CPUs)
  std::string security_dir;    ///< --security: DDS Security credentials for every process
  std::string progress = "auto";  ///< --progress: status line on stderr (auto: on a terminal)
  double stall_s = 0.0;        ///< --stall-timeout: no new recorded step for S s = stalled (0 = off)
  int retries = 0;             ///< --retries: lockstep: start the whole run again after a stall or a failed process
  double pace = 0.0;           ///< --pace: lockstep: at most R simulated s per wall s (0 = unpaced)
  /// --restart NAME=restart|stop (repeatable): what a crashed process does to a real-time run
  /// (restartPolicy). A lockstep run always stops: no restarted service recomputes a step.
  std::vector<std::string> restart;
};

/// Real time: a service that dies (a signal, or an exit code other than usage / cannot
/// start) is started again after kRestartFirstS, then twice as long each time up to
/// kRestartMaxS, at most kRestartsMax times per run; the plant holds the vehicle meanwhile
/// and the service rejoins the running loop. Defaults: restart for supervisor, reference,
/// disturbance, fuzzy and mpc; stop the run for the plant (the vehicle itself: a new one
/// would start the simulation over) and the recorder (its recording would restart empty).
inline constexpr double kRestartFirstS = 0.5;  // the first restart soon: one crash is one fault
inline constexpr double kRestartMaxS = 8.0;    // a crash loop backs off instead of loading discovery
inline constexpr int kRestartsMax = 5;          // then it is a defect: the run stops
/// True when `name` restarts under cfg (the defaults above, overridden by --restart).
/// Throws std::invalid_argument for a malformed --restart.
bool restartPolicy(const RunConfig& cfg, const std::string& name);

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

/// The run's domain: --domain when given (>= 0), else $UVMS_DDS_DOMAIN, else the first of
/// 1..9, 230..232 (from a pid-based start) that no live participant of this host uses
/// (runtime::domainInUse), so two runs started side by side never share one. Throws
/// runtime::UsageError for a bad $UVMS_DDS_DOMAIN or an option above the largest domain.
int runDomain(int option);

/// v as a command-line argument that parses back to the same double (std::to_string
/// keeps 6 decimals: a --pace of 1e-7 would reach the plant as 0, unpaced).
std::string exactNumber(double v);

}  // namespace uvms::launch
