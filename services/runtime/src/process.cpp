#include <uvms/runtime/process.hpp>

#include <sys/prctl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>

#include <spdlog/spdlog.h>

#include <uvms/app/files.hpp>
#include <uvms/runtime/signals.hpp>
#include <uvms/runtime/teardown_watchdog.hpp>
#include <uvms/runtime/time.hpp>

namespace uvms::runtime {

namespace {
constexpr std::int64_t kBeatPeriodNs = kNsPerSec / 4;   // Heartbeat: 4 Hz
constexpr std::int64_t kStatsPeriodNs = kNsPerSec;      // LoopStats: 1 Hz
constexpr std::int64_t kWatchPeriodNs = kNsPerSec / 10; // stuck report, plant gone, missed samples
constexpr std::chrono::milliseconds kFinalStatsBound{500};
constexpr std::int64_t kStuckReportNs = 5 * kNsPerSec;  // lockstep "still waiting" lines
constexpr std::int64_t kPlantGoneNs = 2 * kNsPerSec;    // run_end.hpp
constexpr std::int64_t kIdleWaitNs = kNsPerSec;         // the loop looks at least this often

std::atomic<Process*> g_process{nullptr};
}  // namespace

// ---------------------------------------------------------------- Vehicle

Vehicle::Vehicle(Process& process, std::size_t index)
    : process_(process),
      index_(index),
      id_(process.vehicleId(index)),
      tag_(process.vehicleCount() > 1 ? " v" + std::to_string(process.vehicleId(index)) : std::string()) {}

bool Vehicle::blocked() const {
  for (const auto* o : outputs_)
    if (o->pending()) return true;
  return false;
}

void Vehicle::wakeAt(std::int64_t t) {
  if (t <= 0) return;
  std::int64_t current = due_.load();
  while ((current == 0 || t < current) && !due_.compare_exchange_weak(current, t)) {
  }
  process_.wake(t);
}

// ---------------------------------------------------------------- Process

Process::Process(const ServiceInfo& info, Options options) : info_(info), options_(std::move(options)) {
  stuck_progress_.assign(vehicleCount(), 0);
  stuck_since_.assign(vehicleCount(), 0);
  gone_.assign(vehicleCount(), PlantGoneWatch(std::chrono::nanoseconds(kPlantGoneNs)));
}

Process::~Process() { teardown(kExitFailed); }

PortBase* Process::portOf(const TopicSpec& spec) const {
  for (const auto& p : ports_)
    if (std::strcmp(p->topic(), spec.name) == 0) return p.get();  // no std::string: the loop allocates nothing
  return nullptr;
}

void noteWithheld(const char* topic, std::uint64_t step, Reject reason) {
  spdlog::error("step {}: a {} sample with {} values was withheld, never sent (counted in the stats file; "
                "reported once)", step, topic, rejectName(reason));
}

namespace {
void logRefusal(const RefusalLog::Line& line) {
  if (line.warning) spdlog::warn("{}", line.text);
  else spdlog::info("{}", line.text);
}
}  // namespace

void Process::noteRefused(const WriterId& writer, const char* topic, std::uint32_t vehicle, Reject reason,
                          std::int64_t now) {
  RefusalLog::Line line;  // built only when a burst opens: no allocation per refused sample
  if (refusals_.refused(writer, topic, vehicle, reason, now, line)) logRefusal(line);
}

void Process::endRefusalBursts(std::int64_t now, bool all) {
  if (refusal_lines_.size() != refusals_.maxLines()) {  // once, before the loop's first watch
    refusal_lines_.resize(refusals_.maxLines());
    for (auto& l : refusal_lines_) l.text.reserve(RefusalLog::kLineChars);
  }
  const std::size_t n = refusals_.expireInto(now, refusal_lines_, all);
  for (std::size_t i = 0; i < n; ++i) logRefusal(refusal_lines_[i]);
}

void Process::startTicker(std::int64_t first_ns, std::int64_t period_ns, std::int64_t pause_ns) {
  tick_pause_ = pause_ns;
  tick_first_ = first_ns;
  tick_period_ = period_ns;
  next_tick_k_ = 1;
  previous_tick_wake_ = first_ns;
  wake(first_ns + period_ns);
}

void Process::requestStop() {
  stop_.store(true);
  {
    std::lock_guard<std::mutex> lock(loop_mutex_);
    notified_ = true;
  }
  loop_cv_.notify_all();
}

bool Process::sleepUntil(std::int64_t t) {
  std::unique_lock<std::mutex> lock(loop_mutex_);
  const auto until = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(t));
  loop_cv_.wait_until(lock, until, [&] { return stop_.load(); });
  notified_ = false;
  return !stop_.load();
}

void Process::fail(const std::string& why) {
  spdlog::error("error: {}", why);
  failed_.store(true);
  requestStop();
}

void Process::wake(std::int64_t t) {
  // Only when it is earlier than what the loop thread sleeps towards: every other sample
  // leaves the loop thread asleep (a wake-up costs more than most steps).
  if (t > 0 && t >= target_.load(std::memory_order_relaxed)) return;
  {
    std::lock_guard<std::mutex> lock(loop_mutex_);
    notified_ = true;
  }
  loop_cv_.notify_one();
}

void Process::deferred(Vehicle& vehicle) {
  // Called with the vehicle's lock held.
  if (!vehicle.deferred_) {
    vehicle.deferred_ = true;
    std::lock_guard<std::mutex> lock(deferred_mutex_);
    deferred_vehicles_.push_back(&vehicle);
  }
  wake(0);
}

void Process::flushDeferred() {
  // Loop thread only. Both lists hold every vehicle at most once and were reserved for all
  // of them, so swapping them back and forth allocates nothing.
  {
    std::lock_guard<std::mutex> lock(deferred_mutex_);
    deferred_todo_.swap(deferred_vehicles_);
  }
  for (Vehicle* v : deferred_todo_) {
    bool all = true;
    for (OutputBase* o : v->outputs_) all = o->flushPending() && all;
    deliver(*v, [&] {
      v->deferred_ = false;
      if (!all) {
        deferred(*v);  // stopped meanwhile, or still refused: try again
        return;
      }
      v->progressed();
      v->onWake(monoNs());  // go on with the steps it held back
    });
  }
  deferred_todo_.clear();
}

void Process::runTick(std::int64_t now) {
  std::int64_t tick = tick_first_ + static_cast<std::int64_t>(next_tick_k_) * tick_period_;
  if (tick_pause_ > 0 && now - tick > tick_pause_) {
    // A pause, not jitter: resume from now (the tick due now), the missed ones skipped.
    std::uint64_t k_now = static_cast<std::uint64_t>((now - tick_first_) / tick_period_);
    if (n_steps_ > 0) k_now = std::min<std::uint64_t>(k_now, n_steps_);
    if (k_now > next_tick_k_) {
      spdlog::warn("tick {} came {:.1f} ms late (a pause): resuming at tick {}, {} ticks skipped", next_tick_k_,
                   static_cast<double>(now - tick) * 1e-6, k_now, k_now - next_tick_k_);
      skipped_ticks_ += k_now - next_tick_k_;
      ++pauses_;
      next_tick_k_ = k_now;
      tick = tick_first_ + static_cast<std::int64_t>(next_tick_k_) * tick_period_;
    }
  }
  if (now - tick > tick_period_) ++deadline_misses_;  // woke a whole period late
  const std::int64_t jitter_ns = std::llabs((now - previous_tick_wake_) - tick_period_);
  previous_tick_wake_ = now;
  const std::uint64_t k = next_tick_k_++;
  for (auto& v : vehicles_) {
    deliver(*v, [&] {
      v->telemetry().deadline_misses = deadline_misses_;
      if (v->telemetry().jitter != nullptr) v->telemetry().jitter->add(static_cast<double>(jitter_ns) * 1e-3);
      v->tick(k, now, tick);
    });
  }
}

void Process::fillRejections(std::size_t index, ::uvms::LoopStats& out) const {
  // The vehicle's lock held (its inputs count under it).
  Rejections sum;
  std::uint64_t wrong_vehicle = 0;
  for (const auto& p : ports_) {
    wrong_vehicle += p->wrongVehicle();  // process-wide: no vehicle of this process owns them
    if (const Rejections* r = p->rejected(index))
      for (std::size_t k = 0; k < static_cast<std::size_t>(Reject::kCount); ++k)
        sum.add(static_cast<Reject>(k), r->count(static_cast<Reject>(k)));
  }
  sum.add(Reject::kWrongVehicle, wrong_vehicle);
  out.rejected(sum.total());
  out.rejected_non_finite(sum.count(Reject::kNonFinite));
  out.rejected_out_of_range(sum.count(Reject::kOutOfRange));
  out.rejected_out_of_window(sum.count(Reject::kOutOfWindow));
  out.rejected_stale(sum.count(Reject::kStale));
  out.rejected_duplicate(sum.count(Reject::kDuplicate));
  out.rejected_not_monotone(sum.count(Reject::kNotMonotone));
  out.rejected_wrong_vehicle(sum.count(Reject::kWrongVehicle));
}

void Process::publishTelemetry(std::int64_t now, bool stats, bool final) {
  (void)now;
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    auto& v = vehicles_[i];
    {
      std::lock_guard<std::mutex> lock(v->mutex());
      LoopTelemetry& t = v->telemetry();
      if (final) t.state = ::uvms::SERVICE_STOPPING;
      beat_.vehicle_id(v->id());
      beat_.seq(beat_.seq() + 1);
      beat_.wall_time_ns(wallNs());
      beat_.state(t.state);
      beat_.step(t.step);
      beat_.detail(t.detail.substr(0, 127).c_str());
      if (stats) {
        const Percentiles j = t.jitter != nullptr ? t.jitter->takeWindow() : Percentiles{};
        const Percentiles l = t.latency != nullptr ? t.latency->takeWindow() : Percentiles{};
        loop_stats_.vehicle_id(v->id());
        loop_stats_.steps(t.steps);
        loop_stats_.late(t.late);
        loop_stats_.missing(t.missing);
        loop_stats_.period_jitter_p50_us(j.p50);
        loop_stats_.period_jitter_p99_us(j.p99);
        loop_stats_.period_jitter_max_us(j.max);
        loop_stats_.latency_p50_us(l.p50);
        loop_stats_.latency_p99_us(l.p99);
        loop_stats_.latency_max_us(l.max);
        loop_stats_.deadline_misses(t.deadline_misses);
        fillRejections(i, loop_stats_);
      }
    }
    if (stats) stats_writer_->write(loop_stats_);
    heartbeat_writer_->write(beat_);
  }
}

void Process::watch(std::int64_t now, Service& service) {
  service.poll(*this);
  // The plant's writer of whichever state stream this process follows.
  PortBase* states = portOf(kPlantStateTopic);
  if (states == nullptr) states = portOf(kPlantProgressTopic);
  int state_writers = -1;  // read once, only when some vehicle needs it (a DDS call)
  bool stalled = false;
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    if (v.done()) continue;
    // The plant left without PlantState(N) after this vehicle did its last step.
    bool awaiting = false;
    {
      std::lock_guard<std::mutex> lock(v.mutex());
      awaiting = v.awaitingFinalState();
    }
    if (states != nullptr) {
      if (awaiting && state_writers < 0) state_writers = states->matched();
      const PlantGoneWatch::Clock::time_point t{std::chrono::nanoseconds(now)};
      if (gone_[i].update(awaiting, awaiting ? state_writers : 1, t)) {
        deliver(v, [&] {
          spdlog::warn("did the last step, but the plant left without its final state (no PlantState writer for "
                       "{:.1f} s): ending the run",
                       std::chrono::duration<double>(gone_[i].grace()).count());
          v.plantGone();
        });
      }
    }
    // Lockstep: say which input a stuck step lacks, every 5 s.
    const std::uint64_t p = v.progress();
    if (p != stuck_progress_[i] || stuck_since_[i] == 0) {
      stuck_progress_[i] = p;
      stuck_since_[i] = now;
      continue;
    }
    if (now - stuck_since_[i] >= kNsPerSec / 10) stalled = true;
    if (!lockstep() || now - stuck_since_[i] < kStuckReportNs) continue;
    stuck_since_[i] = now;
    std::string waiting;
    {
      std::lock_guard<std::mutex> lock(v.mutex());
      waiting = v.waitingFor();
    }
    if (waiting.empty()) continue;
    std::string matched;
    for (const auto& port : ports_)
      matched += (matched.empty() ? "" : ", ") + std::string(port->topic()) + " " + std::to_string(port->matched());
    LogTagScope tag(v.logTag());
    spdlog::warn("{} (writers matched: {})", waiting, matched);
  }
  // Nothing moved for 100 ms: look for samples a missed notification left in DDS.
  if (stalled)
    for (auto& port : ports_) port->pollMissed();
}

void Process::loop(Service& service) {
  if (!lockstep()) prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);  // ticks on time, not 50 us late
  const std::int64_t start = monoNs();
  next_beat_ = start;
  next_stats_ = start + kStatsPeriodNs;
  next_watch_ = start + kWatchPeriodNs;
  endRefusalBursts(start, false);  // sizes the summary lines before the loop runs
  for (;;) {
    if (stop_.load()) break;
    std::int64_t now = monoNs();
    flushDeferred();
    if (tick_period_ > 0) {
      const std::int64_t tick = tick_first_ + static_cast<std::int64_t>(next_tick_k_) * tick_period_;
      if (now >= tick) {
        runTick(now);
        now = monoNs();
      }
    }
    for (auto& v : vehicles_) {
      const std::int64_t due = v->due_.load();
      if (due == 0 || due > now) continue;
      std::int64_t expected = due;
      if (!v->due_.compare_exchange_strong(expected, 0)) continue;
      deliver(*v, [&] { v->onWake(now); });
    }
    if (now >= next_beat_) {
      const bool stats = now >= next_stats_;
      publishTelemetry(now, stats, false);
      next_beat_ = now + kBeatPeriodNs;
      if (stats) next_stats_ = now + kStatsPeriodNs;
    }
    if (now >= next_watch_) {
      watch(now, service);
      endRefusalBursts(now, false);
      next_watch_ = now + kWatchPeriodNs;
    }
    if (std::all_of(vehicles_.begin(), vehicles_.end(), [](const auto& v) { return v->done(); })) break;
    // Sleep until the earliest of: the next tick, a vehicle's wake, telemetry, the watch.
    std::int64_t target = std::min({next_beat_, next_watch_, monoNs() + kIdleWaitNs});
    if (tick_period_ > 0)
      target = std::min(target, tick_first_ + static_cast<std::int64_t>(next_tick_k_) * tick_period_);
    for (auto& v : vehicles_) {
      const std::int64_t due = v->due_.load();
      if (due > 0) target = std::min(target, due);
    }
    std::unique_lock<std::mutex> lock(loop_mutex_);
    target_.store(target);
    if (!notified_) {
      const auto until = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(target));
      loop_cv_.wait_until(lock, until, [&] { return notified_; });
    }
    notified_ = false;
    target_.store(0);
  }
}

PortBase* Process::deferredClock() const { return lockstep() ? portOf(kPlantStateTopic) : nullptr; }

bool Process::waitReady(Service& service, int& code) {
  auto conditions = service.readiness(*this);
  // Lockstep: PlantState is subscribed to only once every vehicle holds step 0 of the
  // streams it integrates from there (Vehicle::startInputs); the plant, which waits for its
  // state readers, cannot run ahead of a follower that matched a writer late.
  PortBase* clock = deferredClock();
  std::vector<std::string> held_names;
  if (clock != nullptr) {
    for (auto& v : vehicles_)
      for (const InputBase* in : v->startInputs())
        if (std::find(held_names.begin(), held_names.end(), in->name()) == held_names.end())
          held_names.push_back(in->name());
    for (const auto& name : held_names) {
      conditions.emplace_back(name + "(0) for every vehicle (its writer publishes it before the plant starts)",
                              [this, name] {
                                for (auto& v : vehicles_) {
                                  std::lock_guard<std::mutex> lock(v->mutex());
                                  for (const InputBase* in : v->startInputs())
                                    if (in->name() == name && !in->has(0)) return false;
                                }
                                return true;
                              });
    }
  }
  const auto subscribe = [&] {
    if (clock == nullptr) return;
    clock->open();
    if (!held_names.empty()) {
      std::string list;
      for (const auto& n : held_names) list += (list.empty() ? "" : ", ") + n;
      spdlog::info("subscribed to {}: step 0 of {} held", kPlantStateTopic.name, list);
    }
  };
  if (conditions.empty()) {
    subscribe();
    return true;
  }
  const std::int64_t deadline = monoNs() + static_cast<std::int64_t>(options_.ready_timeout_s * 1e9);
  std::vector<std::string> missing;
  for (;;) {
    missing.clear();
    for (const auto& [name, ready] : conditions)
      if (!ready()) missing.push_back(name);
    if (missing.empty()) {
      subscribe();
      return true;
    }
    if (stop_.load()) {
      code = kExitOk;
      return false;
    }
    if (monoNs() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::string list;
  for (const auto& m : missing) list += (list.empty() ? "" : "; ") + m;
  spdlog::error("peers missing after {} s on domain {} (QoS {}): {}", options_.ready_timeout_s,
                options_.domain, participant_->qosSource().describe(), list);
  code = kExitNoAnswer;
  return false;
}

bool Process::open(Service& service) {
  try {
    ParticipantOptions po;
    po.domain_id = options_.domain;
    po.name = std::string("uvms_") + info_.name;
    po.qos = options_.qos;
    po.lossless_retry = lockstep();
    po.realtime_streams = !lockstep();
    po.shared_memory = info_.shared_memory;
    for (std::size_t i = 0; i < vehicleCount(); ++i) po.vehicles.push_back(vehicleId(i));
    participant_ = std::make_unique<Participant>(po);
    heartbeat_writer_ = std::make_unique<Writer<::uvms::Heartbeat>>(*participant_, kHeartbeatTopic);
    stats_writer_ = std::make_unique<Writer<::uvms::LoopStats>>(*participant_, kLoopStatsTopic);
    beat_.service(info_.name);
    loop_stats_.service(info_.name);
    service.open(*this);
    for (std::size_t i = 0; i < vehicleCount(); ++i) {
      vehicles_.push_back(service.makeVehicle(*this, i));
      std::error_code ec;
      std::filesystem::create_directories(outDir(i), ec);
    }
    deferred_vehicles_.reserve(vehicles_.size());
    deferred_todo_.reserve(vehicles_.size());
    // Samples may flow from here on; lockstep's PlantState after waitReady.
    const PortBase* clock = deferredClock();
    for (auto& p : ports_)
      if (p.get() != clock) p->open();
  } catch (const std::exception& e) {
    spdlog::error("cannot start DDS: {}", e.what());
    return false;
  }
  return true;
}

void Process::writeStatsFiles() {
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    nlohmann::json j;
    {
      std::lock_guard<std::mutex> lock(v.mutex());
      j["service"] = info_.name;
      j["vehicle_id"] = v.id();
      j["clock"] = clockName(clock());
      j["run_id"] = options_.run_id;
      j["scenario"] = options_.scenario;
      j["n_steps"] = n_steps_;
      j["loop_start_unix_s"] = loop_start_unix_s_;
      j["loop_end_unix_s"] = unixSeconds();
      // Samples for vehicles this process does not serve (partitions keep them away).
      std::uint64_t foreign = 0;
      for (const auto& p : ports_) foreign += p->foreign();
      j["foreign_vehicle"] = foreign;
      v.stats(j);
      // Every refusal at a reader, by topic and reason; every sample a guard withheld.
      nlohmann::json rejected = nlohmann::json::object();
      for (const auto& p : ports_)
        if (const Rejections* r = p->rejected(i)) rejected[p->topic()] = r->json();
      j["rejected"] = rejected;
      nlohmann::json withheld = nlohmann::json::object();
      for (const OutputBase* o : v.outputs()) withheld[o->topic()] = o->withheld();
      j["withheld_outputs"] = withheld;
      j["refusal_bursts"] = refusals_.opened();  // process-wide: log lines, not samples
    }
    const std::string path = outDir(i) + "/" + info_.name + ".stats.json";
    try {
      io::writeFileAtomic(path, j.dump(2) + "\n");
      LogTagScope tag(v.logTag());
      spdlog::info("wrote {}", path);
    } catch (const std::exception& e) {
      spdlog::error("cannot write the stats file: {}", e.what());
    }
  }
}

void Process::teardown(int exit_code) {
  for (auto& p : ports_) p->close();  // no callback from here on
  vehicles_.clear();
  // The final LoopStats is the run's record: a reader that learns of the writer's deletion
  // before the sample reaches it drops the sample, and a lost one is repaired only by a live
  // writer. Five of the telemetry profile's 100 ms heartbeat periods allow a few repairs.
  if (stats_writer_) stats_writer_->awaitAcknowledged(kFinalStatsBound);
  heartbeat_writer_.reset();
  stats_writer_.reset();
  writers_.clear();  // lossless writers wait for their acknowledgements first (bounded)
  if (!ports_.empty() || participant_) {
    TeardownWatchdog bound(kTeardownBound, exit_code);
    ports_.clear();
    participant_.reset();
  }
}

int Process::runService(Service& service) {
  try {
    service.configure(*this);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "uvms-%s: %s\n", info_.name, e.what());
    return kExitUsage;
  }
  {
    const SchedulingResult sched = applyScheduling(options_.scheduling, info_.path);
    for (const auto& w : sched.warnings) spdlog::warn("{}", w);
    spdlog::info("scheduling: {}", sched.summary);
  }
  if (!open(service)) {
    teardown(kExitFailed);
    return kExitFailed;
  }
  spdlog::info("running: clock {}{} vehicle{} {}{} domain {} run '{}' QoS {} transports {}, {} steps of {} s",
               clockName(clock()), lockstep() ? "" : " at " + std::to_string(options_.rate_hz) + " Hz",
               vehicleCount() > 1 ? "s" : "", options_.vehicle_id,
               vehicleCount() > 1 ? ".." + std::to_string(vehicleId(vehicleCount() - 1)) : "", options_.domain,
               options_.run_id, participant_->qosSource().describe(), participant_->transportSummary(), n_steps_,
               dt_);
  int code = kExitOk;
  if (waitReady(service, code) && service.startup(*this) && !stop_.load()) {
    loop_start_unix_s_ = unixSeconds();
    const std::int64_t now = monoNs();
    for (auto& v : vehicles_) {
      deliver(*v, [&] {
        v->telemetry().state = ::uvms::SERVICE_RUNNING;
        v->start(now);
      });
    }
    const std::int64_t loop_start = monoNs();
    loop(service);
    if (lockstep() && n_steps_ > 0)
      detail::noteLoopPace(static_cast<double>(monoNs() - loop_start) * 1e-9 / static_cast<double>(n_steps_));
  }
  service.shutdown(*this);
  // Counts are final from here: a sample refused after the last LoopStats but before the
  // stats file would be in only one of them.
  for (auto& p : ports_) p->close();
  for (auto& v : vehicles_) {
    std::lock_guard<std::mutex> lock(v->mutex());
    LogTagScope tag(v->logTag());
    v->finish();
  }
  if (participant_) publishTelemetry(monoNs(), true, true);
  endRefusalBursts(monoNs(), true);  // the summaries of the bursts still open
  writeStatsFiles();
  if (code == kExitOk) code = service.exitCode(*this);
  const int result = failed_.load() ? kExitFailed : code;
  teardown(result);
  return result;
}

int run(Service& service, int argc, char** argv) {
  SignalWatcher signals([] {
    if (Process* p = g_process.load()) p->requestStop();
  });
  const ServiceInfo info = service.info();
  Options options;
  CommandLine command_line(std::string("uvms-") + info.name, info.description);
  command_line.addServiceOptions(options);
  service.addOptions(command_line);
  if (const int code = command_line.parse(argc, argv); code >= 0) return code;
  Process process(info, options);
  g_process.store(&process);
  if (stopRequested()) process.requestStop();
  const int code = process.runService(service);
  if (signals.signalReceived() != 0) spdlog::info("stopped on signal {}", signals.signalReceived());
  g_process.store(nullptr);
  return code;
}

}  // namespace uvms::runtime
