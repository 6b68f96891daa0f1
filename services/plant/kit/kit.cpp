#include <uvms/services/kit.hpp>

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include <spdlog/spdlog.h>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/dds/lifecycle.hpp>
#include <uvms/dds/vehicle_host.hpp>

namespace uvms::services {

namespace {
constexpr std::int64_t kNsPerSec = 1000000000;
constexpr std::int64_t kStatsPeriodNs = kNsPerSec;      // LoopStats: 1 Hz
constexpr std::int64_t kBeatPeriodNs = kNsPerSec / 4;   // Heartbeat: 4 Hz

void usage(const std::string& service, const std::string& what) {
  std::fprintf(stderr, "uvms-%s: %s\n", service.c_str(), what.c_str());
}

}  // namespace

const char* clockName(ClockMode mode) {
  return mode == ClockMode::kRealtime ? "realtime" : "lockstep";
}

int parseCommandLine(int argc, char** argv, const std::string& service, Options& o,
                     sim::Scenario& scenario, const std::function<void(CLI::App&)>& extra) {
  if (const char* env = std::getenv("UVMS_DDS_DOMAIN"); env != nullptr && *env != '\0')
    o.domain_id = static_cast<std::uint32_t>(std::strtoul(env, nullptr, 10));
  CLI::App app{"uvms-" + service + ": uvms-rmpf " + service + " service"};
  app.add_option("--scenario", o.scenario_file, "Scenario JSON file (every parameter)")
      ->required();
  app.add_option("--vehicle-id", o.vehicle_id, "Vehicle id (sample key)")->capture_default_str();
  app.add_option("--vehicles", o.vehicles,
                 "Serve N vehicles (ids --vehicle-id..+N-1) in this one process, a thread each; "
                 "--out must then hold {id}")
      ->capture_default_str();
  app.add_option("--clock", o.clock, "lockstep|realtime (default: lockstep)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--rate-hz", o.rate_hz, "Realtime loop rate [Hz]")
      ->check(CLI::Range(1e-3, 1e5))
      ->capture_default_str();
  app.add_option("--log-level", o.log_level,
                 "trace|debug|info|warn|error (default: $UVMS_LOG_LEVEL or info)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app.add_option("--out", o.out_dir, "Directory for <service>.stats.json")->capture_default_str();
  app.add_option("--run-id", o.run_id, "Run tag written into the stats file");
  app.add_option("--qos", o.qos_file,
                 "Fast DDS XML profiles (default: $FASTRTPS_DEFAULT_PROFILES_FILE or "
                 "config/qos/profiles.xml)");
  app.add_option("--domain", o.domain_id, "DDS domain id (default: $UVMS_DDS_DOMAIN or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--ready-timeout", o.ready_timeout_s,
                 "Bounded wait for the peers' endpoints before starting [s]")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--rt-priority", o.realtime.priority,
                 "SCHED_FIFO priority 1..99 for every thread (0 = default scheduler); a warning "
                 "when not permitted")
      ->capture_default_str();
  app.add_option("--cpu-affinity", o.realtime.cpu_affinity,
                 "CPUs for every thread, e.g. 1 or 0-1,3 (default: all)");
  if (extra) extra(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    usage(service, std::string(e.what()) + " (see --help)");
    return kExitUsage;
  }
  if (std::string err = dds::check_hosted("--out", o.out_dir, o.vehicles); !err.empty()) {
    usage(service, err);
    return kExitUsage;
  }
  try {
    dds::setup_logging(service, o.log_level);
  } catch (const dds::ConfigError& e) {
    usage(service, std::string("UVMS_LOG_LEVEL: ") + e.what() +
                       "; allowed: trace, debug, info, warn, error");
    return kExitUsage;
  }
  try {
    scenario = config::loadScenarioFile(o.scenario_file);
  } catch (const config::ConfigError& e) {
    usage(service, e.what());
    return kExitUsage;
  }
  try {
    dds::validate_realtime(o.realtime);
  } catch (const std::invalid_argument& e) {
    usage(service, e.what());
    return kExitUsage;
  }
  // The scenario format has no clock key (yet): its default is lockstep.
  o.clock_mode = o.clock == "realtime" ? ClockMode::kRealtime : ClockMode::kLockstep;
  // Before the participant: the Fast DDS threads it starts inherit policy and affinity.
  dds::log_realtime(dds::apply_realtime(o.realtime));
  return -1;
}

namespace {

// The participant of a service process, without a vehicle (a host) until one is set.
dds::ParticipantOptions participantOptions(const std::string& service, const Options& o) {
  dds::ParticipantOptions popts;
  popts.domain_id = o.domain_id;
  popts.name = "uvms_" + service;
  popts.qos_file = o.qos_file;
  popts.lossless_retry = o.clock_mode == ClockMode::kLockstep;
  popts.realtime_streams = o.clock_mode == ClockMode::kRealtime;
  return popts;
}

// One body per vehicle in its own thread (uvms/dds/vehicle_host.hpp).
int runHosted(const std::string& service, const Options& o, dds::Waker& waker,
              const VehicleBody& body) {
  const auto n = static_cast<std::size_t>(o.vehicles);
  const auto wakers = dds::make_wakers(n);
  std::vector<Options> per(n, o);
  std::unique_ptr<dds::Participant> host;
  std::vector<std::unique_ptr<dds::Participant>> views;
  try {
    host = std::make_unique<dds::Participant>(participantOptions(service, o));
    for (std::size_t i = 0; i < n; ++i) {
      per[i].vehicle_id = o.vehicle_id + static_cast<std::uint32_t>(i);
      per[i].out_dir = dds::for_vehicle(o.out_dir, per[i].vehicle_id);
      views.push_back(std::make_unique<dds::Participant>(*host, per[i].vehicle_id));
    }
  } catch (const std::exception& e) {
    spdlog::error("cannot start DDS: {}", e.what());
    views.clear();
    host.reset();
    return kExitRuntime;
  }
  spdlog::info("domain {} vehicles {}..{} ({} in this process) clock {} qos '{}' transports {}{}",
               o.domain_id, o.vehicle_id, o.vehicle_id + static_cast<std::uint32_t>(n) - 1, n,
               clockName(o.clock_mode), host->qos_source().file, host->transport_summary(),
               o.run_id.empty() ? "" : " run " + o.run_id);
  const int code = dds::run_vehicle_threads(waker, wakers, o.vehicle_id,
                                            [&](std::size_t i, dds::Waker& w) {
    try {
      return body(per[i], *views[i], w);
    } catch (const dds::DdsError& e) {
      spdlog::error("cannot start DDS: {}", e.what());
    } catch (const std::exception& e) {
      spdlog::error("error: {}", e.what());
    }
    return kExitRuntime;
  });
  views.clear();  // every body's endpoints are gone: the views' pairs, then the participant
  host.reset();
  return code;
}

}  // namespace

int runWithParticipant(const std::string& service, const Options& o, dds::Waker& waker,
                       const VehicleBody& body) {
  if (o.vehicles > 1) return runHosted(service, o, waker, body);
  std::unique_ptr<dds::Participant> participant;
  try {
    dds::ParticipantOptions popts = participantOptions(service, o);
    popts.stream_vehicle = o.vehicle_id;  // only this vehicle's streams reach us
    participant = std::make_unique<dds::Participant>(popts);
  } catch (const std::exception& e) {
    spdlog::error("cannot start DDS: {}", e.what());
    return kExitRuntime;
  }
  spdlog::info("domain {} vehicle {} clock {} qos '{}' transports {}{}", o.domain_id,
               o.vehicle_id, clockName(o.clock_mode), participant->qos_source().file,
               participant->transport_summary(), o.run_id.empty() ? "" : " run " + o.run_id);
  int code = kExitOk;
  try {
    code = body(o, *participant, waker);
  } catch (const dds::DdsError& e) {
    spdlog::error("cannot start DDS: {}", e.what());
    code = kExitRuntime;
  } catch (const std::exception& e) {
    spdlog::error("error: {}", e.what());
    code = kExitRuntime;
  }
  participant.reset();  // after every endpoint body created is gone
  return code;
}

std::int64_t monoNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

double unixSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool sleepUntil(std::int64_t t_ns, const dds::Waker& waker) {
  constexpr std::int64_t kSlice = kNsPerSec / 10;
  for (;;) {
    if (waker.stop_requested()) return false;
    const std::int64_t now = monoNs();
    if (now >= t_ns) return true;
    const std::int64_t target = std::min(t_ns, now + kSlice);
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(target / kNsPerSec);
    ts.tv_nsec = static_cast<long>(target % kNsPerSec);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
}

nlohmann::json toJson(const Percentiles& p) {
  return {{"count", p.count}, {"p50_us", p.p50}, {"p99_us", p.p99}, {"max_us", p.max}};
}

SampleSet::SampleSet(std::size_t window_capacity) : window_(window_capacity) {}

void SampleSet::add(double us) {
  run_.add(us);
  if (window_size_ < window_.size()) window_[window_size_++] = us;
}

Percentiles SampleSet::takeWindow() {
  Percentiles p;
  p.count = window_size_;
  if (window_size_ == 0) return p;
  auto begin = window_.begin();
  auto end = begin + static_cast<std::ptrdiff_t>(window_size_);
  auto nth = [&](double q) {
    auto i = static_cast<std::ptrdiff_t>(std::ceil(q * static_cast<double>(window_size_))) - 1;
    i = std::max<std::ptrdiff_t>(0, i);
    std::nth_element(begin, begin + i, end);
    return *(begin + i);
  };
  p.p50 = nth(0.50);
  p.p99 = nth(0.99);
  p.max = *std::max_element(begin, end);
  window_size_ = 0;
  return p;
}

Percentiles SampleSet::run() const {
  Percentiles p;
  p.count = run_.count();
  p.p50 = run_.quantile(0.50);
  p.p99 = run_.quantile(0.99);
  p.max = run_.max();
  return p;
}

Telemetry::Telemetry(dds::Participant& participant, const std::string& service,
                     std::uint32_t vehicle_id)
    : stats_writer_(participant, dds::kLoopStatsTopic),
      heartbeat_writer_(participant, dds::kHeartbeatTopic) {
  stats_.vehicle_id(vehicle_id);
  stats_.service(service.c_str());
  beat_.vehicle_id(vehicle_id);
  beat_.service(service.c_str());
}

void Telemetry::poll(std::int64_t now_ns, std::uint64_t step, const LoopCounters& counters,
                     SampleSet* jitter, SampleSet* latency) {
  if (now_ns >= next_beat_ns_) {
    publishHeartbeat(now_ns, step);
    next_beat_ns_ = now_ns + kBeatPeriodNs;
  }
  if (next_stats_ns_ == 0) next_stats_ns_ = now_ns + kStatsPeriodNs;
  if (now_ns >= next_stats_ns_) {
    publishStats(counters, jitter, latency);
    next_stats_ns_ = now_ns + kStatsPeriodNs;
  }
}

void Telemetry::finish(std::uint64_t step, const LoopCounters& counters, SampleSet* jitter,
                       SampleSet* latency) {
  publishStats(counters, jitter, latency);
  state_ = ::uvms::SERVICE_STOPPING;
  publishHeartbeat(monoNs(), step);
}

void Telemetry::publishStats(const LoopCounters& c, SampleSet* jitter, SampleSet* latency) {
  const Percentiles j = jitter != nullptr ? jitter->takeWindow() : Percentiles{};
  const Percentiles l = latency != nullptr ? latency->takeWindow() : Percentiles{};
  stats_.steps(c.steps);
  stats_.late(c.late);
  stats_.missing(c.missing);
  stats_.period_jitter_p50_us(j.p50);
  stats_.period_jitter_p99_us(j.p99);
  stats_.period_jitter_max_us(j.max);
  stats_.latency_p50_us(l.p50);
  stats_.latency_p99_us(l.p99);
  stats_.latency_max_us(l.max);
  stats_.deadline_misses(c.deadline_misses);
  stats_writer_.write(stats_);
}

void Telemetry::publishHeartbeat(std::int64_t, std::uint64_t step) {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  beat_.seq(beat_.seq() + 1);
  beat_.wall_time_ns(static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL +
                     static_cast<std::uint64_t>(ts.tv_nsec));
  beat_.state(state_);
  beat_.step(step);
  heartbeat_writer_.write(beat_);
}

bool writeStatsFile(const Options& o, const std::string& service, nlohmann::json body) {
  body["service"] = service;
  body["vehicle_id"] = o.vehicle_id;
  body["clock"] = clockName(o.clock_mode);
  body["run_id"] = o.run_id;
  body["scenario"] = o.scenario_file;
  try {
    std::filesystem::create_directories(o.out_dir);
    const std::string path = (std::filesystem::path(o.out_dir) / (service + ".stats.json")).string();
    io::writeFileAtomic(path, body.dump(2) + "\n");
    spdlog::info("wrote {}", path);
    return true;
  } catch (const std::exception& e) {
    spdlog::error("cannot write the stats file: {}", e.what());
    return false;
  }
}

std::vector<std::string> waitReady(
    const std::vector<std::pair<std::string, std::function<bool()>>>& conditions,
    double timeout_s, const dds::Waker& waker) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_s));
  std::vector<std::string> missing;
  for (;;) {
    missing.clear();
    for (const auto& [name, ready] : conditions)
      if (!ready()) missing.push_back(name);
    if (missing.empty() || waker.stop_requested() ||
        std::chrono::steady_clock::now() >= deadline)
      return missing;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

AheadPublisher::AheadPublisher(const Options& options, const sim::Scenario& scenario,
                               dds::Participant& participant, dds::Waker& waker,
                               std::string service, std::string output_topic,
                               std::uint64_t lookahead, int settle_ms)
    : options_(options),
      service_(std::move(service)),
      output_topic_(std::move(output_topic)),
      lookahead_(lookahead),
      settle_ms_(settle_ms),
      n_steps_(static_cast<std::uint64_t>(scenario.steps())),
      waker_(waker),
      follower_(participant, options.vehicle_id, &waker),
      telemetry_(participant, service_, options.vehicle_id) {}

void AheadPublisher::publishThrough(std::uint64_t last, const Hooks& hooks) {
  if (n_steps_ == 0) return;
  last = std::min(last, n_steps_ - 1);  // steps 0..N-1 have an input; N is the final state
  for (; next_ <= last; ++next_) {
    hooks.publish(next_);
    ++published_;
  }
  counters_.steps = next_;
}

int AheadPublisher::run(const Hooks& hooks) {
  const bool realtime = options_.clock_mode == ClockMode::kRealtime;
  telemetry_.poll(monoNs(), 0, counters_, nullptr, nullptr);
  const std::vector<std::pair<std::string, std::function<bool()>>> conditions = {
      {"a reader on " + output_topic_, [&] { return hooks.matched() >= 1; }}};
  const std::vector<std::string> missing = waitReady(conditions, options_.ready_timeout_s, waker_);
  if (waker_.stop_requested()) return kExitOk;
  if (!missing.empty()) {
    spdlog::error("peers missing after {} s: {}", options_.ready_timeout_s, missing.front());
    return kExitRuntime;
  }
  if (!sleepUntil(monoNs() + static_cast<std::int64_t>(settle_ms_) * 1000000, waker_))
    return kExitOk;
  telemetry_.setState(::uvms::SERVICE_RUNNING);
  // Real time: ahead by at most 8 ms of steps (a request takes effect at the first step not
  // yet published, so this bounds how much later than asked it acts), and at least the next
  // step. So at 1 kHz this service wakes once per 4 states, not on the critical moment of
  // every step, when the plant's state also wakes the control chain.
  const std::uint64_t ahead =
      realtime ? std::clamp<std::uint64_t>(
                     static_cast<std::uint64_t>(options_.rate_hz * kRealtimeAheadS + 1e-9), 1,
                     lookahead_)
               : lookahead_;
  publishThrough(ahead, hooks);
  spdlog::info("{} reader(s) matched on {}; published steps 0..{}", hooks.matched(),
               output_topic_, next_ == 0 ? 0 : next_ - 1);
  int last_matched = hooks.matched();
  const std::size_t batch = std::max<std::size_t>(1, ahead / 2);
  bool final_seen = false;
  bool final_missing = false;  // ended by plant_gone_, not by PlantState(N)
  while (!waker_.stop_requested()) {
    if (hooks.service) hooks.service();
    if (follower_.update()) {
      const std::uint64_t j = follower_.newest();
      if (realtime) next_ = std::max(next_, j);  // never publish for states already past
      publishThrough(j + ahead, hooks);
      latency_.add(static_cast<double>(monoNs() - follower_.newestArrivalNs()) * 1e-3);
      if (j >= n_steps_) {
        final_seen = true;
        break;
      }
    }
    // A reader that matched before the loop moved past step 0 gets the start window again
    // (the samples are pure functions of k, so a repeat is identical).
    const int m = hooks.matched();
    if (m > last_matched && stateStep() == 0 && next_ > 0) {
      const std::uint64_t end = next_;
      for (std::uint64_t k = 0; k < end; ++k) hooks.publish(k);
      republished_ += end;
      spdlog::info("reader joined on {} before step 1: republished steps 0..{}", output_topic_,
                   end - 1);
    }
    last_matched = m;
    if (plant_gone_.check(follower_.seen() && follower_.newest() + 1 >= n_steps_,
                          [&] { return follower_.matched(); })) {
      dds::log_plant_gone(follower_.newest(), plant_gone_);
      final_missing = true;
      break;
    }
    telemetry_.poll(monoNs(), stateStep(), counters_, nullptr, &latency_);
    // We are `ahead` steps ahead, so wake once per half of it, not per state (a thread
    // wake-up costs more CPU here than the samples; docs/performance.md). The short timeout
    // bounds what an unfinished batch waits (the final state, a rejoin).
    if (!waker_.wait_for(batch > 1 ? std::chrono::milliseconds(20) : std::chrono::milliseconds(100),
                         [&] {
                           return follower_.queued() >= batch ||
                                  (hooks.pending && hooks.pending());
                         }))
      ++waits_;
  }
  if (hooks.service) hooks.service();  // answer what is still queued
  telemetry_.finish(stateStep(), counters_, nullptr, &latency_);
  nlohmann::json j;
  j["published"] = published_;
  j["republished"] = republished_;
  j["next_step"] = next_;
  j["n_steps"] = n_steps_;
  j["lookahead"] = ahead;
  j["states_received"] = follower_.received();
  if (hooks.matched) j["matched_readers_at_end"] = hooks.matched();
  j["last_state_step"] = stateStep();
  j["completed"] = final_seen || final_missing;
  j["final_state_missing"] = final_missing;
  j["waits"] = waits_;
  j["latency_state_to_publish"] = toJson(latency_.run());
  j["period_jitter"] = nullptr;  // event-driven loop: no period of its own
  j["deadline_misses"] = 0;
  if (hooks.stats) hooks.stats(j);
  writeStatsFile(options_, service_, std::move(j));
  spdlog::info("{}: published {} samples through step {}",
               final_seen ? "final state seen" : (final_missing ? "plant gone" : "stopped"),
               published_, next_ == 0 ? 0 : next_ - 1);
  return kExitOk;
}

}  // namespace uvms::services
