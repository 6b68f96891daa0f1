#pragma once
/// @file The command line and environment of every service, the recorder and uvmsctl,
/// parsed once, strictly: numbers are whole decimal strings within their range, names are
/// from their list, and anything else is one line naming the option, what is allowed and
/// what was given (exit 2, nothing started).
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <uvms/runtime/parse.hpp>
#include <uvms/runtime/scheduling.hpp>

namespace uvms::runtime {

enum class ClockMode { kLockstep, kRealtime };
const char* clockName(ClockMode mode);

/// Largest --vehicles of one process.
inline constexpr int kMaxHostedVehicles = 256;

/// Options every service and the recorder take (docs/launch.md, "Service options").
struct Options {
  std::string scenario;             ///< --scenario FILE (required)
  std::uint32_t vehicle_id = 0;     ///< --vehicle-id: the first vehicle served
  int vehicles = 1;                 ///< --vehicles: ids vehicle_id .. + N - 1, one process
  ClockMode clock = ClockMode::kLockstep;  ///< --clock lockstep|realtime
  double rate_hz = 1000.0;          ///< --rate-hz: real-time step rate
  std::string log_level;            ///< --log-level (else $UVMS_LOG_LEVEL, else info)
  std::string out = ".";            ///< --out: folder of the service's files ({id}: per vehicle)
  std::string run_id;               ///< --run-id: tag written into logs and stats
  std::vector<std::string> qos;     ///< --qos FILE[,FILE] (else $UVMS_QOS_FILES, else the default)
  std::uint32_t domain = 0;         ///< --domain (else $UVMS_DDS_DOMAIN, else 0)
  double ready_timeout_s = 30.0;    ///< --ready-timeout: bounded wait for the peers [s]
  SchedulingOptions scheduling;     ///< --rt-priority, --cpu-affinity, --offpath-nice
};

/// The one wait of every uvmsctl command for an answer or a first sample [s] (--timeout).
inline constexpr double kToolTimeoutS = 5.0;

/// Options of a tool (uvmsctl): QoS, domain and logging only.
struct ToolOptions {
  std::vector<std::string> qos;
  std::uint32_t domain = 0;
  std::string log_level = "warn";
  /// Where the domain came from: "--domain", "$UVMS_DDS_DOMAIN", "the running uvms-launch
  /// (pid P, run OUT)" or "the default".
  std::string domain_source;
  /// "domain D (<source>), QoS a.xml,b.xml": what a "no answer" line names.
  std::string where() const;
};

/// pattern with every "{id}" replaced by id (per-vehicle files of a process serving several).
std::string forVehicle(const std::string& pattern, std::uint32_t id);

/// Domain id: the option text if given, else $UVMS_DDS_DOMAIN, else 0 (0..232 either way).
std::uint32_t resolveDomain(const std::string& option_text);
/// A tool's domain: as resolveDomain, but before the default 0 the domain of the running
/// launcher (current_run.hpp). `source` says which one it was.
std::uint32_t resolveToolDomain(const std::string& option_text, std::string& source);
/// The QoS files: --qos (a comma-separated list) if given, else $UVMS_QOS_FILES (the same), else
/// the repository's defaults (qos.hpp). Checks that each file exists.
std::vector<std::string> resolveQos(const std::string& option_text);

/// A program's command line: CLI11 with the common options of a service or a tool; the
/// program adds its own to app() before parse().
class CommandLine {
 public:
  CommandLine(std::string program, const std::string& description);
  CLI::App& app() { return app_; }
  /// Adds the options of Options (all services and the recorder).
  void addServiceOptions(Options& options);
  /// Adds the options of ToolOptions (uvmsctl).
  void addToolOptions(ToolOptions& options);
  /// A check run after the common options are converted (service-specific rules); throws
  /// UsageError.
  void check(std::function<void()> fn) { checks_.push_back(std::move(fn)); }
  /// Parses argv and the environment, sets up logging. Returns -1 to go on, otherwise the
  /// exit code (0 after --help, 2 after one line on stderr).
  int parse(int argc, char** argv);
  const std::string& program() const { return program_; }

 private:
  std::string program_;
  CLI::App app_;
  Options* service_ = nullptr;
  ToolOptions* tool_ = nullptr;
  // The raw text of the options converted strictly after parsing.
  std::string vehicle_id_, vehicles_, clock_, rate_, domain_, qos_, ready_, priority_, nice_;
  std::vector<std::function<void()>> checks_;
};

}  // namespace uvms::runtime
