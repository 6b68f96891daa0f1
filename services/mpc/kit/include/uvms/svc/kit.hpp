#pragma once
/// @file What the control-side services (mpc, fuzzy, supervisor) and uvmsctl share: the
/// common command line, start-up (logging, signals, scenario, participant), preallocated
/// loop statistics, per-step sample rings and the consumer side of SupervisorStatus.
/// Candidate for services/common once the other services settle on the same CLI.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <uvms/stats/log_histogram.hpp>

#include <uvms/dds/inbox.hpp>
#include <uvms/dds/lifecycle.hpp>
#include <uvms/dds/participant.hpp>
#include <uvms/dds/realtime.hpp>
#include <uvms/sim/mode_schedule.hpp>
#include <uvms/sim/scenario.hpp>

#include "uvms.h"

namespace uvms::svc {

/// Exit codes of every service: 0 clean stop, 1 cannot start (DDS) or runtime error,
/// 2 bad arguments or configuration.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitUsage = 2;

/// Bad argument or configuration: what() is one line naming it and what is allowed.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Clock { kLockstep, kRealtime };
const char* clockName(Clock clock);

/// The common CLI of every service (docs: the phase-2 brief / docs/launch.md).
struct Options {
  std::string scenario_file;       ///< --scenario (required)
  std::uint32_t vehicle_id = 0;    ///< --vehicle-id (the first one with --vehicles)
  int vehicles = 1;                ///< --vehicles: serve ids vehicle_id..+N-1 (vehicle_host.hpp)
  std::string clock;               ///< --clock lockstep|realtime ("" = scenario, else lockstep)
  double rate_hz = 1000.0;         ///< --rate-hz (realtime)
  std::string log_level;           ///< --log-level (else $UVMS_LOG_LEVEL, else info)
  std::string out = ".";           ///< --out: folder of this service's own files
  std::string run_id;              ///< --run-id: tag for logs
  std::string qos_file;            ///< --qos (else $FASTRTPS_DEFAULT_PROFILES_FILE)
  std::int64_t domain = -1;        ///< --domain (else $UVMS_DDS_DOMAIN, else 0)
  dds::RealtimeOptions realtime;   ///< --rt-priority, --cpu-affinity (uvms/dds/realtime.hpp)
};

/// Adds the common options to app.
void addCommonOptions(CLI::App& app, Options& options);

/// Domain id: --domain if given, else $UVMS_DDS_DOMAIN, else 0. Throws UsageError.
std::uint32_t resolveDomain(std::int64_t option);

/// Everything a service loop needs, set up by runService.
struct Context {
  std::string name;
  Options options;
  Clock clock = Clock::kLockstep;
  sim::Scenario scenario;
  dds::Participant* participant = nullptr;
  dds::Waker* waker = nullptr;
  bool stopRequested() const { return waker->stop_requested(); }
  /// <out>/<file>
  std::string outPath(const std::string& file) const;
};

/// A service: validates its own options/config in configure (throw UsageError), creates
/// its endpoints in open (throw dds::DdsError), loops in run, writes its files in finish.
class Service {
 public:
  virtual ~Service() = default;
  virtual void configure(Context& ctx) = 0;
  virtual void open(Context& ctx) = 0;
  virtual int run(Context& ctx) = 0;
  /// Called after run (also after a runtime error), before the endpoints go.
  virtual void finish(Context& ctx) = 0;
};

/// Parses the common CLI (plus what addOptions adds), sets logging, loads the scenario,
/// creates the participant, runs the service, destroys the service before the
/// participant. Exit codes as above; every failure is one line on stderr or the log.
int runService(int argc, char** argv, const std::string& name, const std::string& description,
               const std::function<void(CLI::App&)>& addOptions,
               const std::function<std::unique_ptr<Service>()>& make, Options& options);

/// Writes json (pretty) to path atomically (temp + rename). Logs instead of throwing.
bool writeJsonFile(const std::string& path, const nlohmann::json& j);

/// Duration samples [us] of a whole run in constant memory (uvms::stats::LogHistogram):
/// add() allocates nothing; count, mean and max are exact, p50/p99 within 0.8 %.
class DurationStats {
 public:
  void add(double us) { hist_.add(us); }
  std::uint64_t count() const { return hist_.count(); }
  /// {count, mean_us, p50_us, p99_us, max_us}.
  nlohmann::json json() const;
  /// Nearest-rank percentile, p in [0, 100].
  double percentile(double p) const { return hist_.quantile(p / 100.0); }
  double max() const { return hist_.max(); }

 private:
  stats::LogHistogram hist_;
};

using SteadyClock = std::chrono::steady_clock;
inline double microsBetween(SteadyClock::time_point a, SteadyClock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

/// Lockstep: when to say that a step cannot be done yet. The first call of due() after
/// progress arms it `every` ahead; it is true once that passes, then again each `every`.
/// A service then logs which input its step lacks (a lost stream shows as one input).
class StuckReport {
 public:
  explicit StuckReport(SteadyClock::duration every = std::chrono::seconds(5)) : every_(every) {}
  void progressed() { at_ = SteadyClock::time_point{}; }
  bool due(SteadyClock::time_point now) {
    if (at_ == SteadyClock::time_point{}) {
      at_ = now + every_;
      return false;
    }
    if (now < at_) return false;
    at_ = now + every_;
    return true;
  }

 private:
  SteadyClock::duration every_;
  SteadyClock::time_point at_{};
};

/// Samples by step index in a fixed ring (lockstep streams arrive ahead of use).
template <class T, std::size_t N = 512>
class StepRing {
 public:
  StepRing() { steps_.fill(kEmpty); }
  /// Stores sample for step; false when it would overwrite a step >= floor (ring too small).
  bool put(std::uint64_t step, const T& sample, std::uint64_t floor) {
    auto& slot = steps_[step % N];
    if (slot != kEmpty && slot != step && slot >= floor) return false;
    slot = step;
    samples_[step % N] = sample;
    return true;
  }
  const T* get(std::uint64_t step) const {
    return steps_[step % N] == step ? &samples_[step % N] : nullptr;
  }
  static constexpr std::size_t capacity() { return N; }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  std::array<std::uint64_t, N> steps_;
  std::array<T, N> samples_{};
};

/// Weight of an IDL mode: MPC 0, RMPF 1, HOLD 0.
double modeWeight(::uvms::Mode mode);

/// Consumer side of SupervisorStatus: the ramps learnt (also from each status's previous
/// ramp, so one missed status loses nothing), the lockstep horizon, w(k) and mode(k).
class StatusTracker {
 public:
  /// Absorbs one status (for our vehicle).
  void absorb(const ::uvms::SupervisorStatus& s);
  bool any() const { return any_; }
  /// Lockstep: has the supervisor promised the ramps for step k?
  bool validThrough(std::uint64_t k) const { return any_ && valid_through_ >= k; }
  double weight(std::uint64_t k) const { return history_.weight(static_cast<long>(k)); }
  ::uvms::Mode mode(std::uint64_t k) const {
    return static_cast<::uvms::Mode>(history_.tag(static_cast<long>(k)));
  }
  /// Start step of the ramp (switch) in force at k.
  std::uint64_t modeStart(std::uint64_t k) const {
    return static_cast<std::uint64_t>(history_.start(static_cast<long>(k)));
  }
  void prune(std::uint64_t k) { history_.prune(static_cast<long>(k)); }
  /// Statuses that skipped more switches than they describe: some ramp was never seen.
  std::uint64_t missedRamps() const { return missed_; }
  std::uint64_t absorbed() const { return absorbed_; }

 private:
  sim::RampHistory history_;
  bool any_ = false;
  std::uint64_t valid_through_ = 0;
  std::uint64_t missed_ = 0;
  std::uint64_t absorbed_ = 0;
  std::uint64_t last_count_ = 0;
};

/// HOLD: the reference frozen at the position of the switch step, zero velocity and
/// acceleration. Remembers the position of the first reference seen at or after the
/// switch step of each HOLD episode.
class HoldReference {
 public:
  /// Returns the reference to control with at step k given the mode in force.
  template <class Ref>
  const Ref& apply(::uvms::Mode mode, std::uint64_t hold_start, const Ref& r, Ref& held) {
    if (mode != ::uvms::MODE_HOLD) {
      active_ = false;
      return r;
    }
    if (!active_ || start_ != hold_start) {
      active_ = true;
      start_ = hold_start;
      held.q = r.q;
      held.qd.setZero();
      held.qdd.setZero();
    }
    return held;
  }

 private:
  bool active_ = false;
  std::uint64_t start_ = 0;
};

}  // namespace uvms::svc
