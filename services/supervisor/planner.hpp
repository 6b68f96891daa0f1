#pragma once
/// @file The supervisor's decisions without DDS: which ramp is in force from which step,
/// how far ahead that is promised (lockstep horizon) and when a runtime request takes
/// effect. The w(k) it implies is bitwise the in-process runner's (sim/mode_schedule.hpp).
#include <chrono>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <uvms/control/rmpf.hpp>

#include "uvms.h"

namespace uvms::supervisor {

using SteadyClock = std::chrono::steady_clock;

/// One switch to come: from `step` on, ramp towards `mode`.
struct PlannedSwitch {
  std::uint64_t step = 0;
  ::uvms::Mode mode = ::uvms::MODE_MPC;
  std::string reason;  ///< "plan" or "request <id> from <requester>"
  bool request = false;
  std::uint64_t request_id = 0;
  std::string requester;
  SteadyClock::time_point arrival{};  ///< request arrival (monotonic)
};

/// A switch as it was put in force.
struct AppliedSwitch {
  PlannedSwitch what;
  ::uvms::Mode from = ::uvms::MODE_MPC;
  double weight_from = 0.0;            ///< weight at the switch step
  std::uint64_t revealed_at = 0;       ///< state step when it was published
  std::uint32_t count = 0;             ///< switch_count after it
};

class Planner {
 public:
  /// plan: switches in non-decreasing step order; blend_steps: ramp length [steps];
  /// lookahead W >= 1 [steps]; lockstep: horizon rules (else realtime: next step).
  Planner(std::vector<PlannedSwitch> plan, long blend_steps, std::uint64_t lookahead,
          bool lockstep);

  /// The newest plant state step j: puts in force every due switch (at most one switch
  /// ahead of j at a time, so each status plus its previous ramp describes every step from
  /// j to its horizon) and extends the horizon to j + W (capped before the next unrevealed
  /// switch). Returns the number of switches put in force (each is a status change).
  int advance(std::uint64_t j);

  /// Schedules a request (mode already validated); at_time < 0 = now. Lockstep: at the
  /// first step beyond every horizon already promised (or at_time's step if later);
  /// realtime: at the current step + 1 (or later). Returns the effect step.
  std::uint64_t schedule(PlannedSwitch sw, double at_time, double dt);

  /// Mode after everything in force and queued (to recognise a request that changes nothing).
  ::uvms::Mode finalMode() const;

  /// Fills every field of a status published at state step j.
  void fill(std::uint32_t vehicle_id, std::uint64_t j, double dt, ::uvms::SupervisorStatus& s) const;

  /// w(k) for a step within the horizon.
  double weight(std::uint64_t k) const;
  ::uvms::Mode mode() const { return mode_; }
  std::uint64_t promised() const { return promised_; }
  /// The newest plant state step given to advance().
  std::uint64_t current() const { return current_; }
  std::uint32_t switchCount() const { return count_; }
  const std::vector<AppliedSwitch>& applied() const { return applied_; }
  std::size_t queued() const { return queue_.size(); }

 private:
  void put(const PlannedSwitch& first, std::uint64_t j);

  std::deque<PlannedSwitch> queue_;
  long blend_steps_;
  std::uint64_t lookahead_;
  bool lockstep_;
  rmpf::BlendRamp cur_;   // weight 0 (MPC) until the first switch, as the runner
  rmpf::BlendRamp prev_;
  ::uvms::Mode mode_ = ::uvms::MODE_MPC;
  ::uvms::Mode prev_mode_ = ::uvms::MODE_MPC;
  std::string reason_ = "initial";
  std::uint64_t current_ = 0;
  std::uint64_t promised_ = 0;
  bool promised_any_ = false;
  std::uint32_t count_ = 0;
  std::vector<AppliedSwitch> applied_;
};

/// "0:mpc,10:rmpf" -> switches (times [s] finite, >= 0, non-decreasing; modes mpc, rmpf,
/// hold) with steps from sim::stepOfTime. Throws std::invalid_argument with one line.
std::vector<PlannedSwitch> parseModePlan(const std::string& text, double dt);

}  // namespace uvms::supervisor
