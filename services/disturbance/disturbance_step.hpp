#pragma once
/// @file The injector's step: DisturbanceApplied(k), the schedule's force at t_k = k dt
/// (exactly as the in-process runner computes it), and the changes a request makes to the
/// schedule from a given step on. No DDS.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <uvms/sim/disturbance.hpp>
#include <uvms/sim/scenario.hpp>

#include "request_check.hpp"
#include "uvms.h"

namespace uvms::disturbance {

class DisturbanceStep {
 public:
  /// Throws std::invalid_argument (one line) when the scenario's disturbances do not build.
  DisturbanceStep(const sim::Scenario& scenario, double max_amplitude);
  void step(std::uint32_t vehicle_id, std::uint64_t k, ::uvms::DisturbanceApplied& out) const;
  /// Applies one request effective from step k; false (and nothing changed) with the reason
  /// when it is invalid. id: the disturbance added or cleared.
  bool apply(const ::uvms::DisturbanceRequest& req, std::uint64_t k, std::string& reason, std::uint32_t& id);
  /// Drops the disturbances whose window closed before step k; says which.
  std::vector<std::string> removeEnded(std::uint64_t k);
  /// The schedule and limits as a DisturbanceList sample, effective from step k.
  void list(std::uint32_t vehicle_id, std::uint64_t k, std::uint64_t revision, ::uvms::DisturbanceList& out) const;
  const DisturbanceLimits& limits() const { return limits_; }
  std::size_t active() const { return schedule_.list().size(); }

 private:
  void forgetCleared();
  double dt_;
  sim::DisturbanceSchedule schedule_;
  DisturbanceLimits limits_;
  std::map<std::uint32_t, std::string> ids_;  // numeric id (acks, CLEAR_ID) -> schedule id
  std::uint32_t next_id_ = 1;
};

}  // namespace uvms::disturbance
