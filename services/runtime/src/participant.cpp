#include <uvms/runtime/participant.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <set>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/rtps/transport/TCPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv6TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <spdlog/spdlog.h>

#include <uvms/runtime/options.hpp>
#include <uvms/runtime/security.hpp>
#include <uvms/runtime/shm.hpp>
#include <uvms/runtime/statistics.hpp>
#include <uvms/runtime/thread_id_cache.hpp>

#include "uvmsTypeObject.h"

namespace uvms::runtime {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

/// Routes Fast DDS's own log to stderr: errors of every category, and the shared-memory
/// transport's warnings (a port found dead or regenerated), which Fast DDS's default
/// (errors only) hides. Plain stdio: Fast DDS's log thread may run during static destruction.
class FastDdsLogBridge : public fdds::LogConsumer {
 public:
  void Consume(const fdds::Log::Entry& entry) override {
    const char* category = entry.context.category != nullptr ? entry.context.category : "";
    const bool error = entry.kind == fdds::Log::Kind::Error;
    if (!error && std::strstr(category, "SHM") == nullptr) return;
    // Logged on every recycled buffer of a busy segment, lost data or not (Fast DDS #6206).
    if (!error && entry.message.find("Buffer is being invalidated") != std::string::npos) return;
    std::fprintf(stderr, "[fastdds] [%s] [%s] %s\n", error ? "error" : "warning", category,
                 entry.message.c_str());
    std::fflush(stderr);
  }
};

void installLogBridge() {
  static std::once_flag once;
  std::call_once(once, [] {
    fdds::Log::ClearConsumers();
    fdds::Log::RegisterConsumer(std::make_unique<FastDdsLogBridge>());
    fdds::Log::SetVerbosity(fdds::Log::Kind::Warning);
  });
}

bool usesShm(const fdds::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports)
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) return true;
  return false;
}

// Removes the SHM transport (ParticipantOptions::shared_memory). Built-in transports become
// UDPv4 alone; a QoS with no other transport keeps SHM, since the tool must still reach
// the services.
// The socket buffer of a UDP-only participant: SHM's port ring held its backlog while the
// process was descheduled, so the socket must: 4 MiB is about 0.6 s of all six streams at
// 1 kHz (about 1 KiB of kernel memory per datagram); Linux caps it at net.core.rmem_max.
constexpr std::uint32_t kUdpOnlyReceiveBuffer = 4u << 20;

void dropSharedMemory(fdds::DomainParticipantQos& qos) {
  auto& transport = qos.transport();
  if (transport.use_builtin_transports) {
    transport.use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->receiveBufferSize = kUdpOnlyReceiveBuffer;
    transport.user_transports.push_back(udp);
    return;
  }
  auto& list = transport.user_transports;
  std::vector<std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface>> kept;
  for (const auto& t : list) {
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) continue;
    if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPTransportDescriptor>(t))
      udp->receiveBufferSize = std::max(udp->receiveBufferSize, kUdpOnlyReceiveBuffer);
    kept.push_back(t);
  }
  if (kept.empty()) {
    spdlog::warn("dds: the QoS has no transport besides shared memory; keeping it");
    return;
  }
  list = kept;
}

// Ids this process's participants hold; the mutex spans choice and creation, so two
// participants created at once in one process never pick the same id.
std::mutex g_ids_mutex;
std::set<int> g_ids_held;

}  // namespace

Participant::Participant(const ParticipantOptions& options)
    : domain_id_(options.domain_id),
      lossless_retry_(options.lossless_retry),
      realtime_streams_(options.realtime_streams),
      vehicles_(options.vehicles) {
  // No files given: $UVMS_QOS_FILES, else the defaults (options.hpp).
  qos_source_ = loadQos(options.qos.empty() ? resolveQos("") : withEndpointFiles(options.qos));
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) != ReturnCode_t::RETCODE_OK) {
    spdlog::warn("dds: participant profile '{}' not found in {}; using Fast DDS built-in defaults",
                 kParticipantProfile, qos_source_.describe());
    qos = factory->get_default_participant_qos();
  }
  qos.name(options.name);
  if (!options.shared_memory) dropSharedMemory(qos);
  // Security comes from the environment (docs/security.md): one credentials folder for
  // every process, each picking its own identity, with any QoS file.
  const SecuritySettings security = applySecurity(qos, options.name);
  if (security.enabled) spdlog::info("dds: security on, identity '{}' from {}", security.identity, security.dir);

  // TypeObjects let discovery tools and other vendors introspect our types. Registered once
  // per process and BEFORE any participant exists: Fast DDS's TypeObject factory is not safe
  // against discovery threads building type objects at the same time.
  static std::once_flag types_once;
  std::call_once(types_once, [] { registeruvmsTypes(); });
  installLogBridge();
  static std::once_flag tid_once;
  std::call_once(tid_once, [] {
    if (!threadIdCacheActive())
      spdlog::warn("dds: this executable does not export syscall (thread_id_cache.hpp): Fast DDS "
                   "asks the kernel for the thread id in every reader operation");
  });

  {
    std::lock_guard<std::mutex> ids_lock(g_ids_mutex);
    // Over shared memory, not the id of a participant that died moments ago: its peers
    // would not hear the new one for ~2 s (participant_slot.hpp).
    if (qos.wire_protocol().participant_id < 0 && usesShm(qos)) {
      const auto& pp = qos.wire_protocol().port;
      PortNumbers ports;
      ports.base = pp.portBase;
      ports.domain_gain = pp.domainIDGain;
      ports.id_gain = pp.participantIDGain;
      ports.d1 = pp.offsetd1;
      ports.d3 = pp.offsetd3;
      chosen_id_ = unusedParticipantId(options.domain_id, ports, "/dev/shm", shm::namesInUse(), [&](int id) {
        const auto uid = static_cast<std::uint32_t>(id);
        if (g_ids_held.count(id) > 0 || udpPortInUse(ports.metatraffic(options.domain_id, uid)) ||
            udpPortInUse(ports.user(options.domain_id, uid)))
          return true;
        // Last, so only the id taken is claimed: a process starting at the same moment skips it.
        ParticipantClaim claim = claimParticipantId("/dev/shm", options.domain_id, id);
        if (claim.fd == -1) return true;
        claim_ = claim;
        return false;
      });
      qos.wire_protocol().participant_id = chosen_id_;
    }
    participant_ = factory->create_participant(options.domain_id, qos);
    if (participant_ == nullptr && chosen_id_ >= 0) {
      spdlog::warn("dds: participant id {} refused; letting Fast DDS choose", chosen_id_);
      releaseParticipantClaim(claim_);
      claim_ = ParticipantClaim{};
      chosen_id_ = -1;
      qos.wire_protocol().participant_id = -1;
      participant_ = factory->create_participant(options.domain_id, qos);
    }
    if (participant_ != nullptr && chosen_id_ >= 0) g_ids_held.insert(chosen_id_);
  }
  if (participant_ == nullptr) {
    releaseParticipantClaim(claim_);
    throw DdsError("cannot create DDS participant on domain " + std::to_string(options.domain_id));
  }
  try {
    if (const std::size_t n = enableStatisticsFromEnv(participant_); n > 0)
      spdlog::info("dds: {} Fast DDS statistics writer(s) enabled (UVMS_DDS_STATISTICS)", n);
  } catch (const std::exception& e) {
    release();
    throw DdsError(e.what());
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!vehicles_.empty()) {
    fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
    fdds::SubscriberQos sq = fdds::SUBSCRIBER_QOS_DEFAULT;
    pq.partition().push_back("");  // the default partition too: tools see every vehicle
    for (const std::uint32_t v : vehicles_) {
      const std::string partition = "vehicle_" + std::to_string(v);
      pq.partition().push_back(partition.c_str());
      sq.partition().push_back(partition.c_str());
    }
    stream_publisher_ = participant_->create_publisher(pq);
    stream_subscriber_ = participant_->create_subscriber(sq);
  }
  if (publisher_ == nullptr || subscriber_ == nullptr ||
      (!vehicles_.empty() && (stream_publisher_ == nullptr || stream_subscriber_ == nullptr))) {
    release();
    throw DdsError("cannot create DDS publisher/subscriber");
  }
  spdlog::info("dds: participant '{}' domain {} QoS {} transports {} participant id {}", options.name,
               options.domain_id, qos_source_.describe(), transportSummary(),
               chosen_id_ >= 0 ? std::to_string(chosen_id_) : std::string("automatic"));
}

void Participant::release() {
  if (participant_ != nullptr) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    participant_ = nullptr;
  }
  std::lock_guard<std::mutex> ids_lock(g_ids_mutex);
  if (chosen_id_ >= 0) g_ids_held.erase(chosen_id_);
  releaseParticipantClaim(claim_);
  claim_ = ParticipantClaim{};
}

Participant::~Participant() { release(); }

fdds::Topic* Participant::topicImpl(const TopicSpec& spec, const char* type_name, fdds::TypeSupport (*make)()) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto found = topics_.find(spec.name);
  if (found != topics_.end()) return found->second;
  if (std::string(type_name) != spec.type_name)
    throw DdsError(std::string("topic ") + spec.name + " carries " + spec.type_name + ", not " + type_name);
  if (participant_->find_type(type_name).empty()) {
    fdds::TypeSupport type = make();
    if (type.get_type_name() != type_name)
      throw DdsError(std::string("generated type registers as '") + type.get_type_name() + "', expected '" +
                     type_name + "'");
    // TypeObject yes (Fast DDS tools introspect it), XTypes TypeInformation no: Cyclone DDS
    // 0.10 rejects Fast DDS 2.9's encoding of it and drops the whole endpoint announcement.
    type->auto_fill_type_information(false);
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
      throw DdsError(std::string("cannot register type ") + type_name);
  }
  fdds::Topic* topic = participant_->create_topic(spec.name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) throw DdsError(std::string("cannot create topic ") + spec.name);
  topics_.emplace(spec.name, topic);
  return topic;
}

fdds::Publisher* Participant::publisherFor(const TopicSpec& spec) const {
  return stream_publisher_ != nullptr && spec.vehicle_partition ? stream_publisher_ : publisher_;
}

fdds::Subscriber* Participant::subscriberFor(const TopicSpec& spec) const {
  return stream_subscriber_ != nullptr && spec.vehicle_partition ? stream_subscriber_ : subscriber_;
}

std::string Participant::transportSummary() const {
  namespace rtps = eprosima::fastdds::rtps;
  const auto& transport = participant_->get_qos().transport();
  std::string out = transport.use_builtin_transports ? "builtin" : "";
  for (const auto& descriptor : transport.user_transports) {
    const auto* d = descriptor.get();
    const char* kind = "other";
    if (dynamic_cast<const rtps::SharedMemTransportDescriptor*>(d) != nullptr) kind = "SHM";
    else if (dynamic_cast<const rtps::UDPv4TransportDescriptor*>(d) != nullptr) kind = "UDPv4";
    else if (dynamic_cast<const rtps::UDPv6TransportDescriptor*>(d) != nullptr) kind = "UDPv6";
    else if (dynamic_cast<const rtps::TCPv4TransportDescriptor*>(d) != nullptr) kind = "TCPv4";
    if (!out.empty()) out += "+";
    out += kind;
  }
  return out;
}

}  // namespace uvms::runtime
