#pragma once
/// @file The supervisor's health table without DDS: who was heard when, whose step still
/// advances, loop statistics, tracking error, and the HealthStatus sample built from it
/// (docs/reliability.md). Times are CLOCK_MONOTONIC nanoseconds given by the caller.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "uvms.h"

namespace uvms::supervisor {

/// How a service is known to be alive.
enum class LivenessSource {
  kHeartbeat,  ///< its Heartbeat (4 Hz): alive while one arrived within the window
  kStream,     ///< its output stream: alive while DDS reports its writer alive
};

struct HealthWindows {
  std::int64_t alive_ns = 1000000000;     ///< heartbeat silence that means "not alive"
  std::int64_t progress_ns = 1000000000;  ///< no step advance for this long = stalled
};

class HealthTable {
 public:
  struct Expected {
    std::string name;
    LivenessSource source;
    /// A participant a run may go without (the recorder): no row, and not unhealthy,
    /// until it is first heard; judged like the others from then on.
    bool optional = false;
  };
  HealthTable(std::vector<Expected> services, HealthWindows windows);

  /// A heartbeat (or a stream sample: state RUNNING, no detail) of service at now.
  void heard(const std::string& service, std::int64_t now, std::uint64_t step,
             ::uvms::ServiceState state, const std::string& detail);
  /// Stream-sourced services: writers DDS reports alive on their output topic.
  void writersAlive(const std::string& service, int alive);
  /// Its newest LoopStats.
  void loopStats(const ::uvms::LoopStats& stats);
  /// A plant state and the reference of the same step (positions).
  void tracking(std::uint64_t step, const std::array<double, 4>& q,
                const std::array<double, 4>& q_ref);
  /// The newest plant state step (the loop runs while it advances).
  void plantStep(std::int64_t now, std::uint64_t step);

  /// Fills every field but vehicle_id, seq, wall_time_ns, mode and t. Counts alive -> not
  /// alive transitions (so call it at a steady rate).
  void evaluate(std::int64_t now, ::uvms::HealthStatus& out);

  /// Largest |q - q_ref| per axis over every tracking() call, and the calls.
  const std::array<double, 4>& trackingErrorMax() const { return err_max_; }
  std::uint64_t trackingChecks() const { return checks_; }

  /// Services not alive or not progressing in the last evaluate(), comma-separated.
  const std::string& unhealthy() const { return unhealthy_; }

 private:
  struct Entry {
    Expected expected;
    bool heard = false;
    std::int64_t last_heard_ns = 0;
    std::uint64_t step = 0;
    std::int64_t step_changed_ns = 0;
    ::uvms::ServiceState state = ::uvms::SERVICE_STARTING;
    std::string detail;
    int writers_alive = 0;
    bool was_alive = false;
    std::uint64_t losses = 0;
    ::uvms::LoopStats stats;
    bool have_stats = false;
  };
  Entry* find(const std::string& service);

  std::vector<Entry> entries_;
  HealthWindows windows_;
  std::uint64_t plant_step_ = 0;
  std::int64_t plant_changed_ns_ = 0;
  bool plant_seen_ = false;
  std::array<double, 4> err_{};
  std::array<double, 4> err_max_{};
  std::uint64_t err_step_ = 0;
  std::uint64_t checks_ = 0;
  std::string unhealthy_;
};

}  // namespace uvms::supervisor
