#include "disturbance_step.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <uvms/conversions/conversions.hpp>
#include <uvms/sim/mode_schedule.hpp>

namespace uvms::disturbance {

DisturbanceStep::DisturbanceStep(const sim::Scenario& scenario, double max_amplitude)
    : dt_(scenario.dt), limits_(limitsFor(max_amplitude, scenario.dt)) {
  // The scenario was validated when parsed; building the schedule validates each spec again.
  if (std::string err = scenario.buildSchedule(schedule_); !err.empty())
    throw std::invalid_argument("--scenario: disturbances: " + err);
  if (schedule_.list().size() > limits_.max_entries)
    throw std::invalid_argument("--scenario: disturbances: at most " + std::to_string(limits_.max_entries) +
                                " (got " + std::to_string(schedule_.list().size()) + ")");
  for (const auto& spec : schedule_.list()) ids_[next_id_++] = spec.id;
}

void DisturbanceStep::step(std::uint32_t vehicle_id, std::uint64_t k, ::uvms::DisturbanceApplied& out) const {
  // t_k = k dt and the schedule's at(t), exactly as the in-process runner computes them.
  const double t = static_cast<double>(k) * dt_;
  const plant::Vec4 force = schedule_.at(t);
  std::uint32_t active = 0;
  for (const auto& s : schedule_.list())
    if (t >= s.start && t - s.start < s.duration) ++active;
  conversions::toIdl(force, active, conversions::Stamp{vehicle_id, k, t}, out);
}

void DisturbanceStep::list(std::uint32_t vehicle_id, std::uint64_t k, std::uint64_t revision,
                           ::uvms::DisturbanceList& list) const {
  list = ::uvms::DisturbanceList{};
  list.vehicle_id(vehicle_id);
  list.revision(revision);
  list.step(k);
  list.t(static_cast<double>(k) * dt_);
  list.dt(dt_);
  list.max_amplitude(limits_.max_amplitude);
  list.max_frequency_hz(limits_.max_frequency_hz);
  list.max_entries(limits_.max_entries);
  for (const auto& [id, name] : ids_) {  // std::map: ascending id
    for (const auto& d : schedule_.list()) {
      if (d.id != name) continue;
      list.id().push_back(id);
      list.name().push_back(name.substr(0, 32));
      list.axis().push_back(static_cast<std::uint32_t>(d.axis));
      list.shape().push_back(static_cast<std::uint32_t>(shapeToIdl(d.shape)));
      list.amplitude().push_back(d.amplitude);
      list.frequency_hz().push_back(d.frequency);
      list.frequency_end_hz().push_back(d.frequency_end);
      list.phase().push_back(d.phase);
      list.offset().push_back(d.offset);
      list.start().push_back(d.start);
      list.duration().push_back(std::isfinite(d.duration) ? d.duration : 0.0);  // 0 = until cleared
      list.width().push_back(d.pulse_width);
      list.seed().push_back(static_cast<std::uint32_t>(d.seed));
    }
  }
}

void DisturbanceStep::forgetCleared() {
  for (auto it = ids_.begin(); it != ids_.end();) {
    bool present = false;
    for (const auto& s : schedule_.list()) present = present || s.id == it->second;
    it = present ? std::next(it) : ids_.erase(it);
  }
}

bool DisturbanceStep::apply(const ::uvms::DisturbanceRequest& req, std::uint64_t k, std::string& reason,
                            std::uint32_t& id) {
  const std::string from = " from step " + std::to_string(k);
  const auto op = static_cast<std::int64_t>(req.op());
  const bool needs_axis = op == ::uvms::DISTURBANCE_ADD || op == ::uvms::DISTURBANCE_CLEAR_AXIS;
  if (needs_axis && req.axis() >= static_cast<std::uint32_t>(plant::kDof)) {
    reason = "axis: must be 0..3 (x, z, pitch, link) (got " + std::to_string(req.axis()) + ")";
    return false;
  }
  switch (op) {
    case ::uvms::DISTURBANCE_ADD: {
      if (std::string err = checkAdd(req, limits_); !err.empty()) {
        reason = err;
        return false;
      }
      if (schedule_.list().size() >= limits_.max_entries) {
        reason = "disturbances: at most " + std::to_string(limits_.max_entries) + " at once (clear some first)";
        return false;
      }
      const double now = static_cast<double>(k) * dt_;
      const sim::DisturbanceSpec spec = toSpec(req, now, "request_" + std::to_string(next_id_));
      // Steps before k are published already: a start in the past acts from k, and one that
      // has ended by then would change nothing, so it is refused rather than "added".
      const bool past = req.start() >= 0.0 && spec.start < now;
      if (past && spec.start + spec.duration <= now) {
        reason = "start: t = " + formatNumber(spec.start) + " s + duration " + formatNumber(spec.duration) +
                 " s ended before now (t = " + formatNumber(now) + " s, step " + std::to_string(k) + ")";
        return false;
      }
      if (std::string err = schedule_.add(spec); !err.empty()) {  // sim validation
        reason = err;
        return false;
      }
      id = next_id_++;
      ids_[id] = spec.id;
      reason = "added id " + std::to_string(id) + ": " + sim::shapeName(spec.shape) + " on " +
               plant::kAxisNames[spec.axis] + " amplitude " + formatNumber(spec.amplitude) + " from t = " +
               formatNumber(spec.start) + " s, effective from step " +
               std::to_string(std::max<long>(static_cast<long>(k), sim::stepOfTime(spec.start, dt_))) +
               (past ? " (start in the past; now step " : " (now step ") + std::to_string(k) + ")";
      return true;
    }
    case ::uvms::DISTURBANCE_CLEAR_ID: {
      const auto it = ids_.find(req.disturbance_id());
      if (it == ids_.end() || !schedule_.clear(it->second)) {
        reason = "disturbance_id: no active disturbance with id " + std::to_string(req.disturbance_id());
        return false;
      }
      id = it->first;
      reason = "cleared id " + std::to_string(id) + " ('" + it->second + "')" + from;
      ids_.erase(it);
      return true;
    }
    case ::uvms::DISTURBANCE_CLEAR_AXIS: {
      const int n = schedule_.clearAxis(static_cast<int>(req.axis()));
      forgetCleared();
      reason = "cleared " + std::to_string(n) + " disturbance(s) on " + plant::kAxisNames[req.axis()] + from;
      return true;
    }
    case ::uvms::DISTURBANCE_CLEAR_ALL: {
      const std::size_t n = schedule_.list().size();
      schedule_.clearAll();
      ids_.clear();
      reason = "cleared all " + std::to_string(n) + " disturbance(s)" + from;
      return true;
    }
    default:
      reason = "op: must be ADD, CLEAR_ID, CLEAR_AXIS or CLEAR_ALL (got " + std::to_string(op) + ")";
      return false;
  }
}

std::vector<std::string> DisturbanceStep::removeEnded(std::uint64_t k) {
  std::vector<std::string> removed;
  const double t_next = static_cast<double>(k) * dt_;
  bool any = false;
  for (const auto& s : schedule_.list()) any = any || s.endedBy(t_next);
  if (!any) return removed;  // the common case: a scan of <= 32 entries, nothing allocated
  for (const auto& [id, name] : ids_)
    for (const auto& s : schedule_.list())
      if (s.id == name && s.endedBy(t_next))
        removed.push_back("id " + std::to_string(id) + " ('" + name + "') ended at t = " +
                          formatNumber(s.start + s.duration) + " s");
  schedule_.removeEnded(t_next);
  forgetCleared();
  return removed;
}

}  // namespace uvms::disturbance
