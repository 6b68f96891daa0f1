#pragma once
/// @file Every DDS topic name, type name and QoS profile name of uvms-rmpf, in one place.
///
/// Topic names: `uvms/<area>/<what>`, lower case, no `rt/` prefix (not a ROS 2 graph).
/// <area> is the producing component; one topic carries every vehicle (samples are keyed
/// by vehicle_id). Type names are the IDL names as fastddsgen registers them
/// (`uvms::<Struct>`). QoS profile names refer to config/qos/endpoints.xml (a writer and a reader
/// profile of the same name exist for each); see docs/topics.md, docs/qos.md.
#include <cstdint>

#include "uvms.h"
#include "uvmsPubSubTypes.h"

namespace uvms::runtime {

/// Endpoint QoS profile names (data_writer and data_reader of the same name).
namespace profile {
inline constexpr const char* kLockstep = "uvms.lockstep";    ///< per-step streams, lossless
/// The same streams' writers in real-time runs (ParticipantOptions::realtime_streams).
inline constexpr const char* kRealtime = "uvms.realtime";
inline constexpr const char* kStatus = "uvms.status";        ///< state for late joiners
inline constexpr const char* kRequest = "uvms.request";      ///< requests and acks (events)
inline constexpr const char* kTelemetry = "uvms.telemetry";  ///< loop statistics
inline constexpr const char* kProgress = "uvms.progress";    ///< the plant's coarse clock
inline constexpr const char* kHeartbeat = "uvms.heartbeat";  ///< liveness, best effort
inline constexpr const char* kBench = "uvms.bench";          ///< transport-floor bench only
}  // namespace profile

/// One topic: its name, the registered type name and the QoS profile of its endpoints.
struct TopicSpec {
  const char* name;
  const char* type_name;
  const char* profile;
  /// Per-step, per-vehicle traffic: a service's endpoints of it live in the partitions of
  /// the vehicles it serves (ParticipantOptions::vehicles); tools in the default one see all.
  bool vehicle_partition = false;
};

inline constexpr TopicSpec kPlantStateTopic{"uvms/plant/state", "uvms::PlantState",
                                            profile::kLockstep, true};
/// The same states, every few steps (runtime/progress.hpp): the clock of the services off
/// the critical path, which publish ahead of it or watch it, so that a state does not wake
/// them (and the plant does not deliver to them) at every step.
inline constexpr TopicSpec kPlantProgressTopic{"uvms/plant/progress", "uvms::PlantState",
                                               profile::kProgress, true};
inline constexpr TopicSpec kReferenceTopic{"uvms/reference/trajectory", "uvms::Reference",
                                           profile::kLockstep, true};
inline constexpr TopicSpec kDisturbanceAppliedTopic{
    "uvms/disturbance/applied", "uvms::DisturbanceApplied", profile::kLockstep, true};
inline constexpr TopicSpec kCompensationTopic{"uvms/control/compensation",
                                              "uvms::Compensation", profile::kLockstep, true};
inline constexpr TopicSpec kActuatorCommandTopic{"uvms/control/command",
                                                 "uvms::ActuatorCommand", profile::kLockstep, true};
inline constexpr TopicSpec kSupervisorStatusTopic{
    "uvms/supervisor/status", "uvms::SupervisorStatus", profile::kStatus, true};
inline constexpr TopicSpec kModeRequestTopic{"uvms/supervisor/mode_request",
                                             "uvms::ModeRequest", profile::kRequest};
inline constexpr TopicSpec kDisturbanceRequestTopic{
    "uvms/disturbance/request", "uvms::DisturbanceRequest", profile::kRequest};
/// The injector's schedule and limits (transient-local: `uvmsctl list` and inject's checks).
inline constexpr TopicSpec kDisturbanceListTopic{
    "uvms/disturbance/active", "uvms::DisturbanceList", profile::kStatus};
/// Supervisor's view of every service (state for late joiners, like the status).
inline constexpr TopicSpec kHealthStatusTopic{"uvms/health/status", "uvms::HealthStatus",
                                              profile::kStatus};
/// One ack topic for every responder (RequestAck.service tells who answered).
inline constexpr TopicSpec kRequestAckTopic{"uvms/request/ack", "uvms::RequestAck",
                                            profile::kRequest};
/// Telemetry and heartbeats are per-vehicle traffic too: the supervisor watches only its own
/// vehicle's six services. In the default partition each supervisor matched the writers of
/// every vehicle, 6 N of them, and past 64 (N > 10) its reliable LoopStats reader had more
/// instances than its max_instances 64 allows (docs/performance.md).
inline constexpr TopicSpec kLoopStatsTopic{"uvms/stats/loop", "uvms::LoopStats",
                                           profile::kTelemetry, true};
inline constexpr TopicSpec kHeartbeatTopic{"uvms/health/heartbeat", "uvms::Heartbeat",
                                           profile::kHeartbeat, true};
/// Transport-floor bench (bench/transport): ping carries a PlantState, pong an
/// ActuatorCommand, so the bench moves the product's message sizes.
inline constexpr TopicSpec kBenchPingTopic{"uvms/bench/ping", "uvms::PlantState",
                                           profile::kBench};
inline constexpr TopicSpec kBenchPongTopic{"uvms/bench/pong", "uvms::ActuatorCommand",
                                           profile::kBench};

/// IDL type -> generated TopicDataType. Specialised for every topic type below.
template <class T>
struct TypeTraits;

#define UVMS_RUNTIME_TYPE_TRAITS(Type)             \
  template <>                                  \
  struct TypeTraits<::uvms::Type> {            \
    using PubSubType = ::uvms::Type##PubSubType; \
    static constexpr const char* kName = "uvms::" #Type; \
  }
UVMS_RUNTIME_TYPE_TRAITS(PlantState);
UVMS_RUNTIME_TYPE_TRAITS(Reference);
UVMS_RUNTIME_TYPE_TRAITS(DisturbanceApplied);
UVMS_RUNTIME_TYPE_TRAITS(Compensation);
UVMS_RUNTIME_TYPE_TRAITS(ActuatorCommand);
UVMS_RUNTIME_TYPE_TRAITS(SupervisorStatus);
UVMS_RUNTIME_TYPE_TRAITS(ModeRequest);
UVMS_RUNTIME_TYPE_TRAITS(DisturbanceRequest);
UVMS_RUNTIME_TYPE_TRAITS(RequestAck);
UVMS_RUNTIME_TYPE_TRAITS(LoopStats);
UVMS_RUNTIME_TYPE_TRAITS(Heartbeat);
UVMS_RUNTIME_TYPE_TRAITS(DisturbanceList);
UVMS_RUNTIME_TYPE_TRAITS(HealthStatus);
#undef UVMS_RUNTIME_TYPE_TRAITS

}  // namespace uvms::runtime
