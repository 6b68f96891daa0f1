#include <uvms/runtime/options.hpp>

#include <cstdlib>
#include <filesystem>

#include <uvms/runtime/current_run.hpp>
#include <uvms/runtime/exit_codes.hpp>
#include <uvms/runtime/logging.hpp>
#include <uvms/runtime/qos.hpp>

namespace uvms::runtime {

const char* exitCodeName(int code) {
  switch (code) {
    case kExitOk: return "ok";
    case kExitFailed: return "failed";
    case kExitUsage: return "usage";
    case kExitNoAnswer: return "no answer";
    case kExitRejected: return "rejected";
    case kExitShmLeftover: return "shared memory left behind";
    case kExitStalled: return "stalled";
    case kExitTimeout: return "timeout";
    case kExitCannotStart: return "cannot start";
    default: return "unknown";
  }
}

const char* clockName(ClockMode mode) { return mode == ClockMode::kRealtime ? "realtime" : "lockstep"; }

std::string forVehicle(const std::string& pattern, std::uint32_t id) {
  static const std::string kKey = "{id}";
  std::string out = pattern;
  const std::string value = std::to_string(id);
  for (std::size_t at = out.find(kKey); at != std::string::npos; at = out.find(kKey, at + value.size()))
    out.replace(at, kKey.size(), value);
  return out;
}


std::uint32_t resolveDomain(const std::string& option_text) {
  if (!option_text.empty())
    return static_cast<std::uint32_t>(parseUnsigned("--domain", option_text, 0, kMaxDomain));
  return domainFromEnvironment().value_or(0);
}

std::uint32_t resolveToolDomain(const std::string& option_text, std::string& source) {
  if (!option_text.empty()) {
    source = "--domain";
    return resolveDomain(option_text);
  }
  if (const auto env = domainFromEnvironment()) {
    source = "$UVMS_DDS_DOMAIN";
    return *env;
  }
  if (const auto run = readCurrentRun()) {
    source = "the running uvms-launch, pid " + std::to_string(run->pid) + ", run " + run->out;
    return run->domain;
  }
  source = "the default: no uvms-launch running";
  return 0;
}

std::string ToolOptions::where() const {
  std::string files;
  for (const auto& f : qos) files += (files.empty() ? "" : ",") + f;
  return "domain " + std::to_string(domain) + " (" + domain_source + "), QoS " + files;
}

std::vector<std::string> resolveQos(const std::string& option_text) {
  std::vector<std::string> files;
  std::string source = "--qos";
  if (!option_text.empty()) {
    files = splitQosList(option_text, source);
  } else if (const char* env = std::getenv(kQosFilesEnv); env != nullptr && *env != '\0') {
    source = kQosFilesEnv;
    files = splitQosList(env, source);
  } else {
    files = defaultQosFiles();
    source = "the default QoS";
  }
  files = withEndpointFiles(files);
  for (const auto& f : files) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(f, ec))
      throw UsageError(source + ": QoS file '" + f + "' not found");
  }
  return files;
}

CommandLine::CommandLine(std::string program, const std::string& description)
    : program_(std::move(program)), app_(description) {}

void CommandLine::addServiceOptions(Options& o) {
  service_ = &o;
  app_.add_option("--scenario", o.scenario, "Scenario JSON (the source of every parameter)")->required();
  app_.add_option("--vehicle-id", vehicle_id_, "Vehicle id (sample key); the first one with --vehicles (default 0)");
  app_.add_option("--vehicles", vehicles_,
                  "Serve N vehicles (ids --vehicle-id..+N-1) in this process, one event loop for "
                  "all; --out must then hold {id} (default 1)");
  app_.add_option("--clock", clock_, "lockstep|realtime (default lockstep)");
  app_.add_option("--rate-hz", rate_, "Real-time step rate [Hz] (default 1000)");
  app_.add_option("--log-level", o.log_level, "trace|debug|info|warn|error|critical|off (default $UVMS_LOG_LEVEL or info)");
  app_.add_option("--out", o.out, "Folder of this service's files (stats JSON); {id}: the vehicle id");
  app_.add_option("--run-id", o.run_id, "Run tag written into the stats");
  app_.add_option("--qos", qos_,
                  "Fast DDS XML files, comma-separated (default $UVMS_QOS_FILES, else "
                  "config/qos/endpoints.xml,shm_udp.xml); endpoints.xml is added from the first "
                  "file's folder when not listed");
  app_.add_option("--domain", domain_, "DDS domain 0..232 (default $UVMS_DDS_DOMAIN or 0)");
  app_.add_option("--ready-timeout", ready_, "Bounded wait for the peers before starting [s] (default 30)");
  app_.add_option("--rt-priority", priority_,
                  "SCHED_FIFO priority 1..99 (off the critical path: 10 lower); 0 = default "
                  "scheduler; a warning when not permitted");
  app_.add_option("--cpu-affinity", o.scheduling.cpu_affinity, "CPUs for every thread, e.g. 1 or 0-1,3 (default: all)");
  app_.add_option("--offpath-nice", nice_,
                  "nice 0..19 for a service off the critical path (reference, disturbance, "
                  "supervisor, recorder); default 0");
}

void CommandLine::addToolOptions(ToolOptions& o) {
  tool_ = &o;
  app_.add_option("--qos", qos_, "Fast DDS XML files, comma-separated (default $UVMS_QOS_FILES or the repository's)");
  app_.add_option("--domain", domain_,
                  "DDS domain 0..232 (default $UVMS_DDS_DOMAIN, else the running uvms-launch's, else 0)");
  app_.add_option("--log-level", o.log_level, "trace|debug|info|warn|error (default warn)");
}

int CommandLine::parse(int argc, char** argv) {
  try {
    app_.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app_.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", program_.c_str(), e.what());
    return kExitUsage;
  }
  try {
    if (service_ != nullptr) {
      Options& o = *service_;
      if (!vehicle_id_.empty())
        o.vehicle_id = static_cast<std::uint32_t>(parseUnsigned("--vehicle-id", vehicle_id_, 0, 0xffffffffULL));
      if (!vehicles_.empty())
        o.vehicles = static_cast<int>(parseUnsigned("--vehicles", vehicles_, 1, kMaxHostedVehicles));
      if (clock_.empty() || clock_ == "lockstep")
        o.clock = ClockMode::kLockstep;
      else if (clock_ == "realtime")
        o.clock = ClockMode::kRealtime;
      else
        throw UsageError("--clock: '" + clock_ + "' is not allowed (lockstep, realtime)");
      if (!rate_.empty()) o.rate_hz = parseNumber("--rate-hz", rate_, 0.0, 100000.0, true);
      if (!ready_.empty()) o.ready_timeout_s = parseNumber("--ready-timeout", ready_, 0.0, 3600.0);
      if (!priority_.empty())
        o.scheduling.rt_priority = static_cast<int>(parseUnsigned("--rt-priority", priority_, 0, 99));
      if (!nice_.empty())
        o.scheduling.offpath_nice = static_cast<int>(parseUnsigned("--offpath-nice", nice_, 0, 19));
      if (!o.scheduling.cpu_affinity.empty()) {
        try {
          (void)parseCpuList(o.scheduling.cpu_affinity);
        } catch (const std::invalid_argument& e) {
          throw UsageError(e.what());
        }
      }
      if (o.vehicles > 1 && o.out.find("{id}") == std::string::npos)
        throw UsageError("--out: must contain {id} when --vehicles > 1, so each vehicle writes its "
                         "own files (got '" + o.out + "')");
      o.domain = resolveDomain(domain_);
      o.qos = resolveQos(qos_);
      setupLogging(program_.substr(program_.rfind('-') == std::string::npos ? 0 : program_.rfind('-') + 1),
                   o.log_level);
    }
    if (tool_ != nullptr) {
      tool_->domain = resolveToolDomain(domain_, tool_->domain_source);
      tool_->qos = resolveQos(qos_);
      setupLogging(program_, tool_->log_level, "warn");
    }
    for (const auto& check : checks_) check();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n", program_.c_str(), e.what());
    return kExitUsage;
  }
  return -1;
}

}  // namespace uvms::runtime
