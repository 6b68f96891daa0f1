#include <uvms/dds/lifecycle.hpp>

#include <pthread.h>
#include <signal.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>

#include <CLI/CLI.hpp>
#include <spdlog/pattern_formatter.h>

#include "log_tag.hpp"

namespace uvms::dds {

namespace detail {
std::string& log_vehicle_tag() {
  thread_local std::string tag;
  return tag;
}
}  // namespace detail

namespace {

// %* of the pattern: the thread's vehicle tag (vehicle_host.hpp), empty in a process that
// serves one vehicle, so its lines read as before.
class VehicleTagFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg&, const std::tm&, spdlog::memory_buf_t& dest) override {
    const std::string& tag = detail::log_vehicle_tag();
    dest.append(tag.data(), tag.data() + tag.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<VehicleTagFlag>();
  }
};

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

}  // namespace

void setup_logging(const std::string& service, const std::string& level) {
  std::string name = level;
  if (name.empty()) {
    const char* env = std::getenv("UVMS_LOG_LEVEL");
    name = (env != nullptr && *env != '\0') ? env : "info";
  }
  const auto parsed = spdlog::level::from_str(name);
  // from_str maps unknown names to "off"; only accept "off" when asked for.
  if (parsed == spdlog::level::off && name != "off")
    throw ConfigError("unknown log level '" + name + "'");
  spdlog::set_level(parsed);
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<VehicleTagFlag>('*').set_pattern("[%H:%M:%S.%e] [" + service +
                                                       "%*] [%^%l%$] %v");
  spdlog::set_formatter(std::move(formatter));
}

SignalWatcher::SignalWatcher(Waker& waker) : waker_(waker) {
  const sigset_t set = stop_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this, set] {
    // sigtimedwait so the destructor can end the thread without sending a signal.
    const timespec period{0, 100 * 1000 * 1000};
    while (!quit_.load()) {
      const int sig = sigtimedwait(&set, nullptr, &period);
      if (sig > 0) {
        signal_.store(sig);
        request_process_stop();  // ends lossless writers' retries too
        waker_.request_stop();
      }
    }
  });
}

SignalWatcher::~SignalWatcher() {
  quit_.store(true);
  if (thread_.joinable()) thread_.join();
}

int run_service(int argc, char** argv, const std::string& name,
                const std::function<std::unique_ptr<Service>()>& make) {
  Waker waker;
  SignalWatcher signals(waker);  // first: before any other thread exists

  ServiceContext ctx;
  ctx.name = name;
  CLI::App app{"uvms-rmpf " + name + " service"};
  app.add_option("--config", ctx.options.config_file, "JSON configuration file");
  app.add_option("--qos", ctx.options.qos_file,
                 "Fast DDS XML profiles (default: $FASTRTPS_DEFAULT_PROFILES_FILE)");
  app.add_option("--log-level", ctx.options.log_level,
                 "trace|debug|info|warn|error|critical|off (default: $UVMS_LOG_LEVEL or info)");
  if (const char* env = std::getenv("UVMS_DDS_DOMAIN"); env != nullptr && *env != '\0')
    ctx.options.domain_id = static_cast<std::uint32_t>(std::strtoul(env, nullptr, 10));
  app.add_option("--domain", ctx.options.domain_id, "DDS domain id (default: $UVMS_DDS_DOMAIN or 0)");
  app.add_option("--vehicle", ctx.options.vehicle_id, "vehicle id (sample key)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    setup_logging(name, ctx.options.log_level);
    ctx.config = nlohmann::json::object();
    if (!ctx.options.config_file.empty()) {
      std::ifstream in(ctx.options.config_file);
      if (!in) throw ConfigError("cannot open config file " + ctx.options.config_file);
      try {
        ctx.config = nlohmann::json::parse(in);
      } catch (const nlohmann::json::parse_error& e) {
        throw ConfigError(ctx.options.config_file + ": " + e.what());
      }
    }
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s: config error: %s\n", name.c_str(), e.what());
    return 2;
  }

  std::unique_ptr<Participant> participant;
  try {
    ParticipantOptions popts;
    popts.domain_id = ctx.options.domain_id;
    popts.name = "uvms_" + name;
    popts.qos_file = ctx.options.qos_file;
    participant = std::make_unique<Participant>(popts);
  } catch (const std::exception& e) {
    spdlog::error("dds error: {}", e.what());
    return 3;
  }
  ctx.participant = participant.get();
  ctx.waker = &waker;

  int code = 0;
  {
    std::unique_ptr<Service> service;
    try {
      service = make();
      service->configure(ctx);
    } catch (const ConfigError& e) {
      spdlog::error("config error: {}", e.what());
      return 2;  // service (and its entities) destroyed before the participant
    } catch (const DdsError& e) {
      spdlog::error("dds error: {}", e.what());
      return 3;
    }
    spdlog::info("running: domain {} vehicle {} qos '{}' transports {}", ctx.options.domain_id,
                 ctx.options.vehicle_id, participant->qos_source().file,
                 participant->transport_summary());
    try {
      code = service->run(ctx);
    } catch (const std::exception& e) {
      spdlog::error("error: {}", e.what());
      code = 1;
    }
    if (signals.signal_received() != 0)
      spdlog::info("stopping on signal {}", signals.signal_received());
  }  // writers/readers go first ...
  participant.reset();  // ... then the participant (delete_contained_entities + delete)
  return code;
}

}  // namespace uvms::dds
