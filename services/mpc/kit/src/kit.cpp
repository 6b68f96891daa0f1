#include <uvms/svc/kit.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <spdlog/spdlog.h>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/dds/vehicle_host.hpp>

namespace uvms::svc {

const char* clockName(Clock clock) {
  return clock == Clock::kRealtime ? "realtime" : "lockstep";
}

void addCommonOptions(CLI::App& app, Options& o) {
  app.add_option("--scenario", o.scenario_file, "scenario JSON (the source of every parameter)")
      ->required();
  app.add_option("--vehicle-id", o.vehicle_id, "vehicle id (sample key), default 0");
  app.add_option("--vehicles", o.vehicles,
                 "serve N vehicles (ids --vehicle-id..+N-1) in this one process, a thread "
                 "each; --out must then hold {id}. Default 1");
  app.add_option("--clock", o.clock, "lockstep|realtime (default: lockstep)");
  app.add_option("--rate-hz", o.rate_hz, "realtime loop rate [Hz], default 1000");
  app.add_option("--log-level", o.log_level,
                 "trace|debug|info|warn|error (default: $UVMS_LOG_LEVEL or info)");
  app.add_option("--out", o.out, "folder for this service's own files (stats JSON)");
  app.add_option("--run-id", o.run_id, "tag for logs");
  app.add_option("--qos", o.qos_file,
                 "Fast DDS XML profiles (default: $FASTRTPS_DEFAULT_PROFILES_FILE)");
  app.add_option("--domain", o.domain, "DDS domain id (default: $UVMS_DDS_DOMAIN or 0)");
  app.add_option("--rt-priority", o.realtime.priority,
                 "SCHED_FIFO priority 1..99 for every thread (0 = default scheduler); a warning "
                 "when not permitted");
  app.add_option("--cpu-affinity", o.realtime.cpu_affinity,
                 "CPUs for every thread, e.g. 1 or 0-1,3 (default: all)");
}

std::uint32_t resolveDomain(std::int64_t option) {
  if (option >= 0) {
    if (option > 232) throw UsageError("--domain: must be 0..232 (got " + std::to_string(option) + ")");
    return static_cast<std::uint32_t>(option);
  }
  const char* env = std::getenv("UVMS_DDS_DOMAIN");
  if (env == nullptr || *env == '\0') return 0;
  char* end = nullptr;
  const unsigned long v = std::strtoul(env, &end, 10);
  if (end == env || *end != '\0' || v > 232)
    throw UsageError(std::string("UVMS_DDS_DOMAIN: must be 0..232 (got '") + env + "')");
  return static_cast<std::uint32_t>(v);
}

std::string Context::outPath(const std::string& file) const {
  return options.out.empty() ? file : options.out + "/" + file;
}

namespace {

void validateCommon(Options& o, Context& ctx) {
  if (o.clock.empty() || o.clock == "lockstep") ctx.clock = Clock::kLockstep;
  else if (o.clock == "realtime") ctx.clock = Clock::kRealtime;
  else throw UsageError("--clock: '" + o.clock + "' is not allowed (lockstep, realtime)");
  if (!(std::isfinite(o.rate_hz) && o.rate_hz > 0.0 && o.rate_hz <= 100000.0))
    throw UsageError("--rate-hz: must be in (0, 100000] (got " + std::to_string(o.rate_hz) + ")");
  try {
    dds::setup_logging(ctx.name, o.log_level);
  } catch (const dds::ConfigError&) {
    throw UsageError("--log-level: '" + o.log_level +
                     "' is not allowed (trace, debug, info, warn, error)");
  }
  try {
    dds::validate_realtime(o.realtime);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (std::string err = dds::check_hosted("--out", o.out, o.vehicles); !err.empty())
    throw UsageError(err);
  try {
    ctx.scenario = config::loadScenarioFile(o.scenario_file);
  } catch (const config::ConfigError& e) {
    throw UsageError(std::string("--scenario: ") + e.what());
  } catch (const std::exception& e) {
    throw UsageError("--scenario: " + o.scenario_file + ": " + e.what());
  }
}

// The participant of a service process, without a vehicle (a host) until one is set.
dds::ParticipantOptions participantOptions(const Context& ctx, std::uint32_t domain) {
  dds::ParticipantOptions popts;
  popts.domain_id = domain;
  popts.name = "uvms_" + ctx.name;
  popts.qos_file = ctx.options.qos_file;
  popts.lossless_retry = ctx.clock == Clock::kLockstep;
  popts.realtime_streams = ctx.clock == Clock::kRealtime;
  return popts;
}

// --vehicles N: one participant, a view and a service per vehicle, each loop in its own
// thread (uvms/dds/vehicle_host.hpp). Every vehicle is configured before DDS starts, so a
// bad option is still one line and exit 2 with nothing created.
int runHosted(const Context& base, std::uint32_t domain,
              const std::function<std::unique_ptr<Service>()>& make, dds::Waker& process) {
  const auto n = static_cast<std::size_t>(base.options.vehicles);
  const auto wakers = dds::make_wakers(n);
  std::vector<Context> ctxs(n, base);
  std::vector<std::unique_ptr<Service>> services;
  for (std::size_t i = 0; i < n; ++i) {
    Context& c = ctxs[i];
    c.options.vehicle_id = base.options.vehicle_id + static_cast<std::uint32_t>(i);
    c.options.out = dds::for_vehicle(base.options.out, c.options.vehicle_id);
    c.waker = wakers[i].get();
    services.push_back(make());
    services.back()->configure(c);  // UsageError: to the caller, exit 2
  }
  dds::log_realtime(dds::apply_realtime(base.options.realtime));
  std::unique_ptr<dds::Participant> host;
  std::vector<std::unique_ptr<dds::Participant>> views;
  auto release = [&] {
    services.clear();  // endpoints, then the views' pairs, then the participant
    views.clear();
    host.reset();
  };
  try {
    host = std::make_unique<dds::Participant>(participantOptions(base, domain));
    for (std::size_t i = 0; i < n; ++i) {
      std::error_code ec;
      std::filesystem::create_directories(ctxs[i].options.out, ec);
      views.push_back(std::make_unique<dds::Participant>(*host, ctxs[i].options.vehicle_id));
      ctxs[i].participant = views.back().get();
      services[i]->open(ctxs[i]);
    }
  } catch (const std::exception& e) {
    spdlog::error("cannot start DDS: {}", e.what());
    release();
    return kExitRuntime;
  }
  spdlog::info("running: clock {} vehicles {}..{} ({} in this process) domain {} run '{}' "
               "scenario '{}' ({} steps of {} s), qos '{}' transports {}",
               clockName(base.clock), base.options.vehicle_id,
               base.options.vehicle_id + static_cast<std::uint32_t>(n) - 1, n, domain,
               base.options.run_id, base.scenario.name, base.scenario.steps(), base.scenario.dt,
               host->qos_source().file, host->transport_summary());
  const int code = dds::run_vehicle_threads(process, wakers, base.options.vehicle_id,
                                            [&](std::size_t i, dds::Waker&) {
    int c = kExitOk;
    try {
      c = services[i]->run(ctxs[i]);
    } catch (const std::exception& e) {
      spdlog::error("runtime error: {}", e.what());
      c = kExitRuntime;
    }
    try {
      services[i]->finish(ctxs[i]);
    } catch (const std::exception& e) {
      spdlog::error("writing outputs failed: {}", e.what());
      if (c == kExitOk) c = kExitRuntime;
    }
    return c;
  });
  release();
  return code;
}

}  // namespace

int runService(int argc, char** argv, const std::string& name, const std::string& description,
               const std::function<void(CLI::App&)>& addOptions,
               const std::function<std::unique_ptr<Service>()>& make, Options& options) {
  dds::Waker waker;
  dds::SignalWatcher signals(waker);  // first: before any other thread exists

  CLI::App app{description};
  addCommonOptions(app, options);
  if (addOptions) addOptions(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "uvms-%s: %s (see --help)\n", name.c_str(), e.what());
    return kExitUsage;
  }

  Context ctx;
  ctx.name = name;
  ctx.options = options;
  ctx.waker = &waker;
  std::unique_ptr<Service> service;
  std::uint32_t domain = 0;
  try {
    validateCommon(options, ctx);
    domain = resolveDomain(options.domain);
    if (options.vehicles > 1) return runHosted(ctx, domain, make, waker);
    service = make();
    service->configure(ctx);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "uvms-%s: %s\n", name.c_str(), e.what());
    return kExitUsage;
  }

  // Before the participant: the Fast DDS threads it starts inherit policy and affinity.
  dds::log_realtime(dds::apply_realtime(options.realtime));
  std::unique_ptr<dds::Participant> participant;
  int code = kExitOk;
  try {
    dds::ParticipantOptions popts = participantOptions(ctx, domain);
    popts.stream_vehicle = ctx.options.vehicle_id;  // only this vehicle's streams reach us
    participant = std::make_unique<dds::Participant>(popts);
    ctx.participant = participant.get();
    service->open(ctx);
  } catch (const std::exception& e) {
    spdlog::error("cannot start DDS: {}", e.what());
    service.reset();  // endpoints before the participant
    participant.reset();
    return kExitRuntime;
  }
  spdlog::info("running: clock {} vehicle {} domain {} run '{}' scenario '{}' ({} steps of {} s), "
               "qos '{}' transports {}",
               clockName(ctx.clock), options.vehicle_id, domain, options.run_id,
               ctx.scenario.name, ctx.scenario.steps(), ctx.scenario.dt,
               participant->qos_source().file, participant->transport_summary());
  try {
    code = service->run(ctx);
  } catch (const std::exception& e) {
    spdlog::error("runtime error: {}", e.what());
    code = kExitRuntime;
  }
  if (signals.signal_received() != 0) spdlog::info("stopping on signal {}", signals.signal_received());
  try {
    service->finish(ctx);
  } catch (const std::exception& e) {
    spdlog::error("writing outputs failed: {}", e.what());
    if (code == kExitOk) code = kExitRuntime;
  }
  service.reset();      // writers/readers first ...
  participant.reset();  // ... then delete_contained_entities + delete_participant
  return code;
}

bool writeJsonFile(const std::string& path, const nlohmann::json& j) {
  try {
    io::writeFileAtomic(path, j.dump(2) + "\n");
    return true;
  } catch (const std::exception& e) {
    spdlog::error("cannot write {}: {}", path, e.what());
    return false;
  }
}

nlohmann::json DurationStats::json() const {
  return nlohmann::json{{"count", hist_.count()},
                        {"mean_us", hist_.mean()},
                        {"p50_us", percentile(50.0)},
                        {"p99_us", percentile(99.0)},
                        {"max_us", hist_.max()}};
}

double modeWeight(::uvms::Mode mode) { return mode == ::uvms::MODE_RMPF ? 1.0 : 0.0; }

void StatusTracker::absorb(const ::uvms::SupervisorStatus& s) {
  ++absorbed_;
  // One status carries its ramp and the one before; a jump of more than two switches
  // means a ramp in between was never seen.
  if (any_ && s.switch_count() > last_count_ + 2) ++missed_;
  last_count_ = std::max(last_count_, static_cast<std::uint64_t>(s.switch_count()));
  const long prev_start = static_cast<long>(s.prev_switch_step());
  const long start = static_cast<long>(s.switch_step());
  history_.add(prev_start,
               rmpf::BlendRamp{s.prev_blend_from(), s.prev_blend_to(), prev_start,
                               static_cast<long>(s.prev_blend_steps())},
               static_cast<int>(s.previous_mode()));
  history_.add(start,
               rmpf::BlendRamp{s.blend_from(), s.blend_to(), start,
                               static_cast<long>(s.blend_steps())},
               static_cast<int>(s.mode()));
  valid_through_ = std::max(valid_through_, s.valid_through_step());
  any_ = true;
}

}  // namespace uvms::svc
