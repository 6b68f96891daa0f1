#include "sample_json.hpp"

#include <ctime>

#include <uvms/conversions/conversions.hpp>
#include <uvms/plant/model.hpp>

namespace uvms::ctl {

namespace {
using nlohmann::json;

template <class A>
json arr(const A& a) {
  return json(std::vector<double>(a.begin(), a.end()));
}

const char* opName(::uvms::DisturbanceOp op) {
  switch (op) {
    case ::uvms::DISTURBANCE_ADD: return "add";
    case ::uvms::DISTURBANCE_CLEAR_ID: return "clear_id";
    case ::uvms::DISTURBANCE_CLEAR_AXIS: return "clear_axis";
    case ::uvms::DISTURBANCE_CLEAR_ALL: return "clear_all";
  }
  return "?";
}

const char* shapeName(::uvms::DisturbanceShape s) {
  switch (s) {
    case ::uvms::SHAPE_STEP: return "step";
    case ::uvms::SHAPE_SINE: return "sine";
    case ::uvms::SHAPE_SQUARE: return "square";
    case ::uvms::SHAPE_RAMP: return "ramp";
    case ::uvms::SHAPE_PULSE: return "pulse";
    case ::uvms::SHAPE_NOISE: return "noise";
    case ::uvms::SHAPE_CHIRP: return "chirp";
  }
  return "?";
}

const char* stateName(::uvms::ServiceState s) {
  switch (s) {
    case ::uvms::SERVICE_STARTING: return "starting";
    case ::uvms::SERVICE_RUNNING: return "running";
    case ::uvms::SERVICE_STOPPING: return "stopping";
    case ::uvms::SERVICE_FAULT: return "fault";
  }
  return "?";
}

template <class T>
class Tap final : public JsonTap {
 public:
  Tap(runtime::Participant& p, const runtime::TopicSpec& spec, runtime::Waker& waker)
      : reader_(p, spec, runtime::ReaderOptions{256, &waker}) {}
  bool pop(json& out) override {
    T sample;
    if (!reader_.pop(sample)) return false;
    out = toJson(sample);
    return true;
  }
  std::size_t queued() const override { return reader_.queued(); }

 private:
  runtime::Reader<T> reader_;
};

template <class T>
EchoTopic entry(const runtime::TopicSpec& spec) {
  return EchoTopic{&spec, [&spec](runtime::Participant& p, runtime::Waker& w) -> std::unique_ptr<JsonTap> {
                     return std::make_unique<Tap<T>>(p, spec, w);
                   }};
}
}  // namespace

json toJson(const ::uvms::PlantState& s) {
  return {{"vehicle_id", s.vehicle_id()}, {"step", s.step()}, {"t", s.t()},
          {"q", arr(s.q())}, {"qd", arr(s.qd())}, {"tau_applied", arr(s.tau_applied())},
          {"tau_withheld", arr(s.tau_withheld())}, {"held", s.held()}};
}
json toJson(const ::uvms::Reference& s) {
  return {{"vehicle_id", s.vehicle_id()}, {"step", s.step()}, {"t", s.t()},
          {"q", arr(s.q())}, {"qd", arr(s.qd())}, {"qdd", arr(s.qdd())}};
}
json toJson(const ::uvms::DisturbanceApplied& s) {
  return {{"vehicle_id", s.vehicle_id()}, {"step", s.step()}, {"t", s.t()},
          {"force", arr(s.force())}, {"active", s.active()}};
}
json toJson(const ::uvms::Compensation& s) {
  return {{"vehicle_id", s.vehicle_id()}, {"step", s.step()},         {"t", s.t()},
          {"delta_est", arr(s.delta_est())}, {"rho", arr(s.rho())},   {"u_fuzzy", arr(s.u_fuzzy())},
          {"total", arr(s.total())},         {"weight", s.weight()}};
}
json toJson(const ::uvms::ActuatorCommand& s) {
  return {{"vehicle_id", s.vehicle_id()}, {"step", s.step()},
          {"t", s.t()},                   {"tau", arr(s.tau())},
          {"tau_mpc", arr(s.tau_mpc())},  {"mode", conversions::toString(s.mode())},
          {"weight", s.weight()},         {"source", std::string(s.source().c_str())}};
}
json toJson(const ::uvms::SupervisorStatus& s) {
  return {{"vehicle_id", s.vehicle_id()},
          {"mode", conversions::toString(s.mode())},
          {"previous_mode", conversions::toString(s.previous_mode())},
          {"switch_step", s.switch_step()},
          {"blend_steps", s.blend_steps()},
          {"step", s.step()},
          {"t", s.t()},
          {"switch_count", s.switch_count()},
          {"reason", std::string(s.reason().c_str())},
          {"valid_through_step", s.valid_through_step()},
          {"blend_from", s.blend_from()},
          {"blend_to", s.blend_to()},
          {"prev_switch_step", s.prev_switch_step()},
          {"prev_blend_steps", s.prev_blend_steps()},
          {"prev_blend_from", s.prev_blend_from()},
          {"prev_blend_to", s.prev_blend_to()},
          {"weight", s.weight()}};
}
json toJson(const ::uvms::ModeRequest& s) {
  return {{"vehicle_id", s.vehicle_id()}, {"request_id", s.request_id()},
          {"requester", std::string(s.requester().c_str())},
          {"mode", conversions::toString(s.mode())}, {"at_time", s.at_time()}};
}
json toJson(const ::uvms::DisturbanceRequest& s) {
  return {{"vehicle_id", s.vehicle_id()},
          {"request_id", s.request_id()},
          {"requester", std::string(s.requester().c_str())},
          {"op", opName(s.op())},
          {"disturbance_id", s.disturbance_id()},
          {"axis", s.axis()},
          {"shape", shapeName(s.shape())},
          {"amplitude", s.amplitude()},
          {"frequency_hz", s.frequency_hz()},
          {"frequency_end_hz", s.frequency_end_hz()},
          {"phase", s.phase()},
          {"offset", s.offset()},
          {"start", s.start()},
          {"duration", s.duration()},
          {"width", s.width()},
          {"seed", s.seed()}};
}
json toJson(const ::uvms::RequestAck& s) {
  return {{"vehicle_id", s.vehicle_id()}, {"request_id", s.request_id()},
          {"service", std::string(s.service().c_str())}, {"accepted", s.accepted()},
          {"reason", std::string(s.reason().c_str())}, {"assigned_id", s.assigned_id()}};
}
json toJson(const ::uvms::LoopStats& s) {
  return {{"vehicle_id", s.vehicle_id()},
          {"service", std::string(s.service().c_str())},
          {"steps", s.steps()},
          {"late", s.late()},
          {"missing", s.missing()},
          {"period_jitter_p50_us", s.period_jitter_p50_us()},
          {"period_jitter_p99_us", s.period_jitter_p99_us()},
          {"period_jitter_max_us", s.period_jitter_max_us()},
          {"latency_p50_us", s.latency_p50_us()},
          {"latency_p99_us", s.latency_p99_us()},
          {"latency_max_us", s.latency_max_us()},
          {"deadline_misses", s.deadline_misses()},
          {"rejected", s.rejected()},
          {"rejected_by_reason",
           {{"non_finite", s.rejected_non_finite()},
            {"out_of_range", s.rejected_out_of_range()},
            {"out_of_window", s.rejected_out_of_window()},
            {"stale", s.rejected_stale()},
            {"duplicate", s.rejected_duplicate()},
            {"not_monotone", s.rejected_not_monotone()},
            {"wrong_vehicle", s.rejected_wrong_vehicle()}}}};
}
json toJson(const ::uvms::Heartbeat& s) {
  return {{"vehicle_id", s.vehicle_id()}, {"service", std::string(s.service().c_str())},
          {"seq", s.seq()},               {"wall_time_ns", s.wall_time_ns()},
          {"state", stateName(s.state())}, {"step", s.step()},
          {"detail", std::string(s.detail().c_str())}};
}
double ageSeconds(std::uint64_t wall_ns) {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9 -
         static_cast<double>(wall_ns) * 1e-9;
}
json toJson(const ::uvms::HealthStatus& h) {
  json services = json::array();
  for (std::size_t i = 0; i < h.service().size(); ++i) {
    const std::uint32_t st = h.state()[i];
    services.push_back({{"service", std::string(h.service()[i].c_str())},
                        {"alive", static_cast<bool>(h.alive()[i])},
                        {"progressing", static_cast<bool>(h.progressing()[i])},
                        {"state", st <= static_cast<std::uint32_t>(::uvms::SERVICE_FAULT)
                                      ? stateName(static_cast<::uvms::ServiceState>(st))
                                      : "?"},
                        {"step", h.service_step()[i]},
                        {"silent_s", h.silent_s()[i]},
                        {"losses", h.losses()[i]},
                        {"loop_steps", h.loop_steps()[i]},
                        {"late", h.late()[i]},
                        {"missing", h.missing()[i]},
                        {"deadline_misses", h.deadline_misses()[i]},
                        {"latency_p99_us", h.latency_p99_us()[i]},
                        {"rejected", i < h.rejected().size() ? h.rejected()[i] : 0},
                        {"detail", std::string(h.detail()[i].c_str())}});
  }
  return {{"vehicle_id", h.vehicle_id()},
          {"seq", h.seq()},
          {"wall_time_ns", h.wall_time_ns()},
          {"age_s", ageSeconds(h.wall_time_ns())},
          {"mode", conversions::toString(h.mode())},
          {"step", h.step()},
          {"t", h.t()},
          {"all_alive", h.all_alive()},
          {"tracking_error", arr(h.tracking_error())},
          {"tracking_error_max", arr(h.tracking_error_max())},
          {"services", services}};
}
json toJson(const ::uvms::DisturbanceList& s) {
  json entries = json::array();
  for (std::size_t i = 0; i < s.id().size(); ++i) {
    const auto shape = static_cast<::uvms::DisturbanceShape>(s.shape().at(i));
    const std::uint32_t axis = s.axis().at(i);
    entries.push_back({{"id", s.id().at(i)},
                       {"name", s.name().at(i)},
                       {"axis", axis < 4 ? plant::kAxisNames[axis] : "?"},
                       {"shape", shapeName(shape)},
                       {"amplitude", s.amplitude().at(i)},
                       {"frequency_hz", s.frequency_hz().at(i)},
                       {"frequency_end_hz", i < s.frequency_end_hz().size() ? s.frequency_end_hz().at(i) : 0.0},
                       {"phase", s.phase().at(i)},
                       {"offset", s.offset().at(i)},
                       {"start", s.start().at(i)},
                       {"duration", s.duration().at(i)},
                       {"width", s.width().at(i)},
                       {"seed", s.seed().at(i)}});
  }
  return {{"vehicle_id", s.vehicle_id()},
          {"revision", s.revision()},
          {"step", s.step()},
          {"t", s.t()},
          {"dt", s.dt()},
          {"limits",
           {{"max_amplitude", s.max_amplitude()},
            {"max_frequency_hz", s.max_frequency_hz()},
            {"max_entries", s.max_entries()}}},
          {"disturbances", entries}};
}

const std::vector<EchoTopic>& echoTopics() {
  static const std::vector<EchoTopic> topics{
      entry<::uvms::PlantState>(runtime::kPlantStateTopic),
      entry<::uvms::Reference>(runtime::kReferenceTopic),
      entry<::uvms::DisturbanceApplied>(runtime::kDisturbanceAppliedTopic),
      entry<::uvms::Compensation>(runtime::kCompensationTopic),
      entry<::uvms::ActuatorCommand>(runtime::kActuatorCommandTopic),
      entry<::uvms::SupervisorStatus>(runtime::kSupervisorStatusTopic),
      entry<::uvms::HealthStatus>(runtime::kHealthStatusTopic),
      entry<::uvms::ModeRequest>(runtime::kModeRequestTopic),
      entry<::uvms::DisturbanceRequest>(runtime::kDisturbanceRequestTopic),
      entry<::uvms::DisturbanceList>(runtime::kDisturbanceListTopic),
      entry<::uvms::RequestAck>(runtime::kRequestAckTopic),
      entry<::uvms::LoopStats>(runtime::kLoopStatsTopic),
      entry<::uvms::Heartbeat>(runtime::kHeartbeatTopic),
  };
  return topics;
}

}  // namespace uvms::ctl
