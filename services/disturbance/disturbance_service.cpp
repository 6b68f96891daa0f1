#include "disturbance_service.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include <uvms/dds/conversions.hpp>

namespace uvms::services {


DisturbanceService::DisturbanceService(const Options& options,
                                       const DisturbanceServiceOptions& dist_options,
                                       const sim::Scenario& scenario,
                                       dds::Participant& participant, dds::Waker& waker)
    : options_(options),
      dist_options_(dist_options),
      scenario_(scenario),
      writer_(participant, dds::kDisturbanceAppliedTopic),
      request_reader_(participant, dds::kDisturbanceRequestTopic, dds::ReaderOptions{64, &waker}),
      ack_writer_(participant, dds::kRequestAckTopic),
      list_writer_(participant, dds::kDisturbanceListTopic),
      limits_(limitsFor(dist_options.max_amplitude, scenario.dt)),
      loop_(options, scenario, participant, waker, "disturbance",
            dds::kDisturbanceAppliedTopic.name, dist_options.lookahead, dist_options.settle_ms) {
  // The scenario was validated when parsed; building the schedule validates each spec again.
  if (std::string err = scenario_.buildSchedule(schedule_); !err.empty())
    throw std::runtime_error("disturbances: " + err);
  for (const auto& spec : schedule_.list()) {
    spdlog::info("disturbance id {} = '{}': {} on {} amplitude {} from t = {} s", next_id_,
                 spec.id, sim::shapeName(spec.shape), plant::kAxisNames[spec.axis],
                 spec.amplitude, spec.start);
    ids_[next_id_++] = spec.id;
  }
  if (schedule_.list().size() > limits_.max_entries)
    throw std::runtime_error("disturbances: at most " + std::to_string(limits_.max_entries) +
                             " (got " + std::to_string(schedule_.list().size()) + ")");
  publishList();  // transient-local: `uvmsctl list` works before the loop starts
}

void DisturbanceService::publishList() {
  ::uvms::DisturbanceList list;
  list.vehicle_id(options_.vehicle_id);
  list.revision(++revision_);
  const std::uint64_t k = loop_.nextStep();
  list.step(k);
  list.t(static_cast<double>(k) * scenario_.dt);
  list.dt(scenario_.dt);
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
  if (!list_writer_.write(list)) spdlog::warn("disturbance list revision {} refused by DDS", revision_);
}

void DisturbanceService::publish(std::uint64_t k) {
  // t_k = k dt and the schedule's at(t), exactly as the in-process runner computes them.
  const double t = static_cast<double>(k) * scenario_.dt;
  const plant::Vec4 force = schedule_.at(t);
  std::uint32_t active = 0;
  for (const auto& s : schedule_.list())
    if (t >= s.start && t - s.start < s.duration) ++active;
  dds::to_idl(force, active, dds::Stamp{options_.vehicle_id, k, t}, msg_);
  writer_.write(msg_);
}

void DisturbanceService::forgetCleared() {
  for (auto it = ids_.begin(); it != ids_.end();) {
    bool present = false;
    for (const auto& s : schedule_.list()) present = present || s.id == it->second;
    it = present ? std::next(it) : ids_.erase(it);
  }
}

bool DisturbanceService::apply(const ::uvms::DisturbanceRequest& req, std::string& reason,
                               std::uint32_t& id) {
  const std::uint64_t k = loop_.nextStep();  // changes take effect from here on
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
        reason = "disturbances: at most " + std::to_string(limits_.max_entries) +
                 " at once (clear some first)";
        return false;
      }
      const sim::DisturbanceSpec spec =
          toSpec(req, static_cast<double>(k) * scenario_.dt, "request_" + std::to_string(next_id_));
      if (std::string err = schedule_.add(spec); !err.empty()) {  // sim validation
        reason = err;
        return false;
      }
      id = next_id_++;
      ids_[id] = spec.id;
      reason = "added id " + std::to_string(id) + ": " + sim::shapeName(spec.shape) + " on " +
               plant::kAxisNames[spec.axis] + " amplitude " + formatNumber(spec.amplitude) +
               " from t = " + formatNumber(spec.start) + " s, effective" + from;
      return true;
    }
    case ::uvms::DISTURBANCE_CLEAR_ID: {
      const auto it = ids_.find(req.disturbance_id());
      if (it == ids_.end() || !schedule_.clear(it->second)) {
        reason = "disturbance_id: no active disturbance with id " +
                 std::to_string(req.disturbance_id());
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
      reason = "cleared " + std::to_string(n) + " disturbance(s) on " +
               plant::kAxisNames[req.axis()] + from;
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

void DisturbanceService::removeEnded() {
  // Only once the loop is past step 0: before, a late reader gets steps 0.. republished.
  if (loop_.stateStep() == 0) return;
  const double t_next = static_cast<double>(loop_.nextStep()) * scenario_.dt;
  bool any = false;
  for (const auto& s : schedule_.list()) any = any || s.endedBy(t_next);
  if (!any) return;  // the common case: a scan of <= 32 entries, nothing allocated
  for (const auto& [id, name] : ids_)
    for (const auto& s : schedule_.list())
      if (s.id == name && s.endedBy(t_next))
        spdlog::info("disturbance id {} ('{}') ended at t = {} s: removed from the list", id, name,
                     s.start + s.duration);
  ended_ += static_cast<std::uint64_t>(schedule_.removeEnded(t_next));
  forgetCleared();
  publishList();
}

void DisturbanceService::handleRequests() {
  removeEnded();  // before the requests: an ended entry never makes an ADD find the list full
  ::uvms::DisturbanceRequest req;
  ::uvms::RequestAck ack;
  while (request_reader_.pop(req)) {
    if (req.vehicle_id() != options_.vehicle_id) continue;  // another vehicle's injector
    const std::string requester = req.requester().c_str();
    if (const auto* seen = answered_.find(requester, req.request_id())) {
      ack_writer_.write(*seen);  // a retry: same answer, nothing applied again
      continue;
    }
    std::string reason;
    std::uint32_t id = 0;
    const bool ok = apply(req, reason, id);
    (ok ? accepted_ : rejected_) += 1;
    if (ok) publishList();
    if (ok)
      spdlog::info("request {} from '{}' accepted at state step {}: {}", req.request_id(),
                   req.requester().c_str(), loop_.stateStep(), reason);
    else
      spdlog::warn("request {} from '{}' rejected: {}", req.request_id(), req.requester().c_str(),
                   reason);
    ack.vehicle_id(req.vehicle_id());
    ack.request_id(req.request_id());
    ack.service("disturbance");
    ack.accepted(ok);
    if (reason.size() > 127) reason.resize(127);  // string<128>
    ack.reason(reason.c_str());
    ack.assigned_id(ok && req.op() == ::uvms::DISTURBANCE_ADD ? id : 0);
    answered_.remember(requester, req.request_id(), ack);
    if (!ack_writer_.write(ack)) spdlog::warn("ack of request {} refused by DDS", req.request_id());
  }
}

int DisturbanceService::run() {
  AheadPublisher::Hooks hooks;
  hooks.publish = [this](std::uint64_t k) { publish(k); };
  hooks.matched = [this] { return writer_.matched(); };
  hooks.pending = [this] { return request_reader_.queued() > 0; };
  hooks.service = [this] { handleRequests(); };
  hooks.stats = [this](nlohmann::json& j) {
    j["requests_accepted"] = accepted_;
    j["requests_rejected"] = rejected_;
    j["active_disturbances"] = schedule_.list().size();
    j["ended_removed"] = ended_;
    j["max_amplitude"] = dist_options_.max_amplitude;
    j["write_failures"] = writer_.failures();
  };
  return loop_.run(hooks);
}

}  // namespace uvms::services
