#pragma once
/// @file The one Fast DDS 2.9 participant of a process, with one Publisher/Subscriber pair
/// for the default partition and one for the vehicles the process serves. QoS comes only
/// from the XML files (qos.hpp).
#include <cstdint>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <uvms/runtime/participant_slot.hpp>
#include <uvms/runtime/qos.hpp>
#include <uvms/runtime/topics.hpp>

namespace uvms::runtime {

/// Any failure to set up DDS (profile missing, entity refused). One-line message.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ParticipantOptions {
  std::uint32_t domain_id = 0;
  std::string name = "uvms";        ///< participant name seen by discovery tools
  std::vector<std::string> qos;     ///< XML files (qos.hpp); empty: $UVMS_QOS_FILES, else the defaults
  /// Lockstep runs: writers of the lossless streams (profile uvms.lockstep) retry a refused
  /// write until it is accepted or the process stops, instead of dropping the sample: a
  /// dropped step can never be recomputed, so every consumer would wait for it for ever.
  bool lossless_retry = false;
  /// Real-time runs: writers of the lockstep-profile streams use profile uvms.realtime
  /// (KEEP_LAST), so a dead or slow reader costs samples, never a blocked write.
  bool realtime_streams = false;
  /// The vehicles this process serves. The endpoints of the per-step topics
  /// (TopicSpec::vehicle_partition) live in their partitions: writers in {"", "vehicle_<id>"
  /// for each}, readers in {"vehicle_<id>" for each}. So a service never matches another
  /// process's vehicles, while a tool in the default partition sees every vehicle. Empty:
  /// the default partition only (tools).
  std::vector<std::uint32_t> vehicles;
  /// False for short-lived participants (uvmsctl): the shared-memory transport is dropped
  /// from the QoS's transports. Fast DDS 2.9 keeps every peer's SHM port mapped for the
  /// life of the process, so each tool call over SHM would add a mapping to every service
  /// for ever (their RSS grew with every call); over UDP a tool leaves nothing behind.
  bool shared_memory = true;
};

/// One DomainParticipant. Registers every IDL type's TypeObject once per process (tools
/// introspect them). Destruction deletes every contained entity, then the participant, and
/// releases its participant-id claim (nothing of it stays in /dev/shm).
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* native() const { return participant_; }
  const QosSource& qosSource() const { return qos_source_; }
  std::uint32_t domainId() const { return domain_id_; }
  /// The RTPS participant id picked for it (participant_slot.hpp); -1 when Fast DDS chose.
  int chosenParticipantId() const { return chosen_id_; }
  bool losslessRetry() const { return lossless_retry_; }
  bool realtimeStreams() const { return realtime_streams_; }
  const std::vector<std::uint32_t>& vehicles() const { return vehicles_; }

  /// The Publisher / Subscriber for spec's endpoints.
  eprosima::fastdds::dds::Publisher* publisherFor(const TopicSpec& spec) const;
  eprosima::fastdds::dds::Subscriber* subscriberFor(const TopicSpec& spec) const;

  /// Registers T (once) and returns the topic for spec (created once, shared).
  template <class T>
  eprosima::fastdds::dds::Topic* topic(const TopicSpec& spec) {
    using PubSub = typename TypeTraits<T>::PubSubType;
    return topicImpl(spec, TypeTraits<T>::kName,
                     [] { return eprosima::fastdds::dds::TypeSupport(new PubSub()); });
  }

  /// Transports the participant runs, e.g. "SHM+UDPv4" ("builtin": Fast DDS's built-in set).
  std::string transportSummary() const;

 private:
  eprosima::fastdds::dds::Topic* topicImpl(const TopicSpec& spec, const char* type_name,
                                           eprosima::fastdds::dds::TypeSupport (*make)());
  void release();

  std::uint32_t domain_id_ = 0;
  bool lossless_retry_ = false;
  bool realtime_streams_ = false;
  std::vector<std::uint32_t> vehicles_;
  QosSource qos_source_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  int chosen_id_ = -1;
  ParticipantClaim claim_;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::Publisher* stream_publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* stream_subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace uvms::runtime
