#include "disturbance_service.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include <uvms/dds/conversions.hpp>

namespace uvms::services {

namespace {
std::string number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

bool shapeFromIdl(std::int64_t shape, sim::DisturbanceShape& out) {
  switch (shape) {
    case ::uvms::SHAPE_STEP: out = sim::DisturbanceShape::kStep; return true;
    case ::uvms::SHAPE_SINE: out = sim::DisturbanceShape::kSine; return true;
    case ::uvms::SHAPE_SQUARE: out = sim::DisturbanceShape::kSquare; return true;
    case ::uvms::SHAPE_RAMP: out = sim::DisturbanceShape::kRamp; return true;
    case ::uvms::SHAPE_PULSE: out = sim::DisturbanceShape::kPulse; return true;
    case ::uvms::SHAPE_NOISE: out = sim::DisturbanceShape::kNoise; return true;
    default: return false;
  }
}
}  // namespace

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
      sim::DisturbanceSpec spec;
      if (!shapeFromIdl(static_cast<std::int64_t>(req.shape()), spec.shape)) {
        reason = "shape: must be one of STEP, SINE, SQUARE, RAMP, PULSE, NOISE (got " +
                 std::to_string(static_cast<std::int64_t>(req.shape())) + ")";
        return false;
      }
      const double limit = dist_options_.max_amplitude;
      if (std::isfinite(req.amplitude()) && std::fabs(req.amplitude()) > limit) {
        reason = "amplitude: must be within +-" + number(limit) + " (got " +
                 number(req.amplitude()) + ")";
        return false;
      }
      if (std::isfinite(req.offset()) && std::fabs(req.offset()) > limit) {
        reason = "offset: must be within +-" + number(limit) + " (got " + number(req.offset()) + ")";
        return false;
      }
      if (std::isnan(req.start()) || req.start() == HUGE_VAL) {
        reason = "start: must be a finite number [s], < 0 = now (got " + number(req.start()) + ")";
        return false;
      }
      if (std::isnan(req.duration())) {
        reason = "duration: must be a number [s], <= 0 = until cleared (got nan)";
        return false;
      }
      spec.id = "request_" + std::to_string(next_id_);
      spec.axis = static_cast<int>(req.axis());
      spec.amplitude = req.amplitude();
      spec.frequency = req.frequency_hz();
      spec.phase = req.phase();
      spec.offset = req.offset();
      spec.start = req.start() < 0.0 ? static_cast<double>(k) * scenario_.dt : req.start();
      // IDL contract: duration <= 0 means until cleared.
      spec.duration = req.duration() > 0.0 ? req.duration() : HUGE_VAL;
      spec.pulse_width = req.width();
      spec.seed = req.seed();
      if (std::string err = schedule_.add(spec); !err.empty()) {  // sim validation
        reason = err;
        return false;
      }
      id = next_id_++;
      ids_[id] = spec.id;
      reason = "added id " + std::to_string(id) + ": " + sim::shapeName(spec.shape) + " on " +
               plant::kAxisNames[spec.axis] + " amplitude " + number(spec.amplitude) +
               " from t = " + number(spec.start) + " s, effective" + from;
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

void DisturbanceService::handleRequests() {
  ::uvms::DisturbanceRequest req;
  ::uvms::RequestAck ack;
  while (request_reader_.pop(req)) {
    if (req.vehicle_id() != options_.vehicle_id) continue;  // another vehicle's injector
    std::string reason;
    std::uint32_t id = 0;
    const bool ok = apply(req, reason, id);
    (ok ? accepted_ : rejected_) += 1;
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
    j["max_amplitude"] = dist_options_.max_amplitude;
    j["write_failures"] = writer_.failures();
  };
  return loop_.run(hooks);
}

}  // namespace uvms::services
