#include <uvms/dds/participant.hpp>
#include <uvms/dds/participant_slot.hpp>
#include <uvms/shm/in_use.hpp>
#include <uvms/dds/statistics.hpp>
#include <uvms/dds/security.hpp>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/rtps/transport/TCPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv6TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <spdlog/spdlog.h>

#include "uvmsTypeObject.h"

namespace uvms::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

constexpr const char* kProfilesEnv = "FASTRTPS_DEFAULT_PROFILES_FILE";

bool file_exists(const std::string& path) { return std::ifstream(path).good(); }

std::mutex& load_mutex() {
  static std::mutex m;
  return m;
}

/// Routes Fast DDS's own log to stderr: errors of every category, and the shared-memory
/// transport's warnings (a port found dead or regenerated: docs/reliability.md, "Open points"),
/// which Fast DDS's default (errors only) hides. Plain stdio, not spdlog: Fast DDS's log
/// thread may still run during static destruction.
class FastDdsLogBridge : public fdds::LogConsumer {
 public:
  void Consume(const fdds::Log::Entry& entry) override {
    const char* category = entry.context.category != nullptr ? entry.context.category : "";
    const bool error = entry.kind == fdds::Log::Kind::Error;
    if (!error && std::strstr(category, "SHM") == nullptr) return;
    // Logged on every recycled buffer of a busy segment, lost data or not (Fast DDS issue
    // #6206): the flood test's peer printed it 47,000 times in one run.
    if (!error && entry.message.find("Buffer is being invalidated") != std::string::npos) return;
    std::fprintf(stderr, "[fastdds] [%s] [%s] %s\n", error ? "error" : "warning", category,
                 entry.message.c_str());
    std::fflush(stderr);
  }
};

void install_log_bridge() {
  static std::once_flag once;
  std::call_once(once, [] {
    fdds::Log::ClearConsumers();
    fdds::Log::RegisterConsumer(std::make_unique<FastDdsLogBridge>());
    fdds::Log::SetVerbosity(fdds::Log::Kind::Warning);
  });
}

}  // namespace

QosSource load_qos_profiles(const std::string& qos_file) {
  std::lock_guard<std::mutex> lock(load_mutex());
  static bool loaded = false;
  static std::string loaded_file;

  // Decide the file: explicit > environment > the repository default. Every choice goes
  // through the environment variable, which is the one way Fast DDS 2.9 loads a default
  // file (and child processes then inherit the same choice).
  std::string file = qos_file;
  const char* env = std::getenv(kProfilesEnv);
  if (file.empty() && env != nullptr && *env != '\0') file = env;
#ifdef UVMS_DEFAULT_QOS_FILE
  if (file.empty() && file_exists(UVMS_DEFAULT_QOS_FILE)) file = UVMS_DEFAULT_QOS_FILE;
#endif

  if (loaded) {
    if (!qos_file.empty() && qos_file != loaded_file)
      throw DdsError("QoS file '" + qos_file + "' requested but '" + loaded_file +
                     "' is already loaded in this process");
  } else {
    if (!file.empty()) {
      if (!file_exists(file)) throw DdsError("QoS file not found: " + file);
      ::setenv(kProfilesEnv, file.c_str(), 1);
    }
    if (fdds::DomainParticipantFactory::get_instance()->load_profiles() !=
        ReturnCode_t::RETCODE_OK)
      throw DdsError("Fast DDS could not load the QoS profiles in '" + file + "'");
    loaded = true;
    loaded_file = file;
  }

  QosSource source;
  source.file = loaded_file;
  fdds::DomainParticipantQos qos;
  source.participant_profile_found =
      fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
          kParticipantProfile, qos) == ReturnCode_t::RETCODE_OK;
  return source;
}

namespace {
std::atomic<bool> g_process_stop{false};

bool uses_shm(const fdds::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports)
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t))
      return true;
  return false;
}

// Ids this process's participants hold; the mutex spans choice and creation, so two
// participants created at once in one process never pick the same id.
std::mutex g_ids_mutex;
std::set<int> g_ids_held;
std::map<int, int> g_id_claims;  // id -> flock descriptor (claim_participant_id)

void release_claim_nts(int id) {
  const auto it = g_id_claims.find(id);
  if (it == g_id_claims.end()) return;
  release_participant_claim(it->second);
  g_id_claims.erase(it);
}

void release_participant_id(int id) {
  if (id < 0) return;
  std::lock_guard<std::mutex> ids_lock(g_ids_mutex);
  g_ids_held.erase(id);
  release_claim_nts(id);
}
}  // namespace

bool process_stop_requested() { return g_process_stop.load(std::memory_order_relaxed); }
void request_process_stop() { g_process_stop.store(true); }

Participant::Participant(const ParticipantOptions& options)
    : domain_id_(options.domain_id),
      lossless_retry_(options.lossless_retry),
      realtime_streams_(options.realtime_streams),
      stream_vehicle_(options.stream_vehicle) {
  qos_source_ = load_qos_profiles(options.qos_file);
  auto* factory = fdds::DomainParticipantFactory::get_instance();

  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  if (factory->get_participant_qos_from_profile(options.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    spdlog::warn("dds: participant profile '{}' not found (QoS file '{}'); using Fast DDS "
                 "built-in defaults",
                 options.participant_profile, qos_source_.file);
    qos = factory->get_default_participant_qos();
  }
  qos.name(options.name);
  // Security comes from the environment (docs/security.md): one credentials folder for
  // every process, each picking its own identity, with any QoS file.
  const SecuritySettings security = apply_security(qos, options.name);
  if (security.enabled)
    spdlog::info("dds: security on, identity '{}' from {}", security.identity, security.dir);

  // TypeObjects let discovery tools and other vendors introspect our types. Registered
  // once per process and BEFORE any participant exists: Fast DDS's TypeObject factory is
  // not safe against discovery threads building type objects at the same time (seen as
  // "DYN_TYPES Error applying annotation" and a crash when done after creation).
  static std::once_flag types_once;
  std::call_once(types_once, [] { registeruvmsTypes(); });
  install_log_bridge();

  {
    std::lock_guard<std::mutex> ids_lock(g_ids_mutex);
    // Over shared memory, not the id of a participant that died moments ago: its peers
    // would not hear the new one for ~2 s (participant_slot.hpp, docs/reliability.md).
    if (qos.wire_protocol().participant_id < 0 && uses_shm(qos)) {
      const auto& pp = qos.wire_protocol().port;
      PortNumbers ports;
      ports.base = pp.portBase;
      ports.domain_gain = pp.domainIDGain;
      ports.id_gain = pp.participantIDGain;
      ports.d1 = pp.offsetd1;
      ports.d3 = pp.offsetd3;
      chosen_id_ = unused_participant_id(options.domain_id, ports, "/dev/shm",
                                         uvms::shm::names_in_use(), [&](int id) {
        if (g_ids_held.count(id) > 0 ||
            udp_port_in_use(ports.metatraffic(options.domain_id, static_cast<std::uint32_t>(id))) ||
            udp_port_in_use(ports.user(options.domain_id, static_cast<std::uint32_t>(id))))
          return true;
        // Last, so only the id taken is claimed: a process starting at the same moment
        // skips it (it had found the same id free).
        const int claim = claim_participant_id("/dev/shm", options.domain_id, id);
        if (claim == -1) return true;
        if (claim >= 0) g_id_claims[id] = claim;
        return false;
      });
      qos.wire_protocol().participant_id = chosen_id_;
    }
    participant_ = factory->create_participant(options.domain_id, qos);
    if (participant_ == nullptr && chosen_id_ >= 0) {
      spdlog::warn("dds: participant id {} refused; letting Fast DDS choose", chosen_id_);
      release_claim_nts(chosen_id_);
      chosen_id_ = -1;
      qos.wire_protocol().participant_id = -1;
      participant_ = factory->create_participant(options.domain_id, qos);
    }
    if (participant_ != nullptr && chosen_id_ >= 0) g_ids_held.insert(chosen_id_);
  }
  if (participant_ == nullptr)
    throw DdsError("cannot create DDS participant on domain " +
                   std::to_string(options.domain_id));
  // Fast DDS statistics topics (for Fast DDS Monitor) when UVMS_DDS_STATISTICS asks for them.
  try {
    if (const std::size_t n = enable_statistics_from_env(participant_); n > 0)
      spdlog::info("dds: {} Fast DDS statistics writer(s) enabled (UVMS_DDS_STATISTICS)", n);
  } catch (const std::exception& e) {
    factory->delete_participant(participant_);
    participant_ = nullptr;
    release_participant_id(chosen_id_);
    throw DdsError(e.what());
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (stream_vehicle_) createStreamPair();
  if (publisher_ == nullptr || subscriber_ == nullptr ||
      (stream_vehicle_ && (stream_publisher_ == nullptr || stream_subscriber_ == nullptr))) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    participant_ = nullptr;
    release_participant_id(chosen_id_);
    throw DdsError("cannot create DDS publisher/subscriber");
  }
  spdlog::info("dds: participant '{}' domain {} QoS file '{}' transports {} participant id {}",
                options.name, options.domain_id, qos_source_.file, transport_summary(),
                chosen_id_ >= 0 ? std::to_string(chosen_id_) : std::string("automatic"));
}

void Participant::createStreamPair() {
  const std::string partition = "vehicle_" + std::to_string(*stream_vehicle_);
  fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
  pq.partition().push_back("");  // the default partition too: tools see every vehicle
  pq.partition().push_back(partition.c_str());
  stream_publisher_ = participant_->create_publisher(pq);
  fdds::SubscriberQos sq = fdds::SUBSCRIBER_QOS_DEFAULT;
  sq.partition().push_back(partition.c_str());
  stream_subscriber_ = participant_->create_subscriber(sq);
}

Participant::Participant(Participant& host, std::uint32_t vehicle)
    : host_(&host),
      domain_id_(host.domain_id_),
      lossless_retry_(host.lossless_retry_),
      realtime_streams_(host.realtime_streams_),
      stream_vehicle_(vehicle),
      qos_source_(host.qos_source_),
      participant_(host.participant_),
      publisher_(host.publisher_),
      subscriber_(host.subscriber_) {
  if (host.host_ != nullptr || host.stream_vehicle_)
    throw DdsError("a vehicle view needs a host participant without a vehicle of its own");
  createStreamPair();
  if (stream_publisher_ == nullptr || stream_subscriber_ == nullptr) {
    if (stream_publisher_ != nullptr) participant_->delete_publisher(stream_publisher_);
    if (stream_subscriber_ != nullptr) participant_->delete_subscriber(stream_subscriber_);
    throw DdsError("cannot create the publisher/subscriber of vehicle " + std::to_string(vehicle));
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  if (host_ != nullptr) {  // a view: only its own pair (its endpoints are already gone)
    participant_->delete_publisher(stream_publisher_);
    participant_->delete_subscriber(stream_subscriber_);
    return;
  }
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  release_participant_id(chosen_id_);
}

fdds::Topic* Participant::topic_impl(const TopicSpec& spec, const char* type_name,
                                     fdds::TypeSupport (*make)()) {
  if (host_ != nullptr) return host_->topic_impl(spec, type_name, make);
  std::lock_guard<std::mutex> lock(mutex_);
  auto found = topics_.find(spec.name);
  if (found != topics_.end()) return found->second;
  if (std::string(type_name) != spec.type_name)
    throw DdsError(std::string("topic ") + spec.name + " carries " + spec.type_name +
                   ", not " + type_name);
  if (participant_->find_type(type_name).empty()) {
    fdds::TypeSupport type = make();
    if (type.get_type_name() != type_name)
      throw DdsError(std::string("generated type registers as '") + type.get_type_name() +
                     "', expected '" + type_name + "'");
    // TypeObject yes (Fast DDS tools introspect it), XTypes TypeInformation (PID 0x75) no:
    // Cyclone DDS 0.10 rejects Fast DDS 2.9's encoding of it and drops the whole endpoint
    // announcement, so a Cyclone reader never matches and a reliable writer waits for its
    // acks (test CycloneInterop, docs/monitoring.md).
    type->auto_fill_type_information(false);
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
      throw DdsError(std::string("cannot register type ") + type_name);
  }
  fdds::Topic* topic = participant_->create_topic(spec.name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) throw DdsError(std::string("cannot create topic ") + spec.name);
  topics_.emplace(spec.name, topic);
  return topic;
}

fdds::Publisher* Participant::publisher_for(const TopicSpec& spec) const {
  return stream_publisher_ != nullptr && spec.vehicle_partition ? stream_publisher_ : publisher_;
}

fdds::Subscriber* Participant::subscriber_for(const TopicSpec& spec) const {
  return stream_subscriber_ != nullptr && spec.vehicle_partition ? stream_subscriber_
                                                                   : subscriber_;
}

std::string Participant::transport_summary() const {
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

namespace detail {

void warn_write_retry(const TopicSpec& spec) {
  spdlog::warn("{}: a reader is behind and the writer's history is full; retrying (lockstep "
               "streams are lossless)", spec.name);
}

void note_polled(const char* topic, std::uint64_t times) {
  if (times == 1 || times % 100 == 0)
    spdlog::info("{}: the loop's own poll took sample(s) no listener call had stored yet "
                 "({} time(s) so far): a notification was late or missed", topic, times);
}

bool is_lossless(const TopicSpec& spec) { return std::strcmp(spec.profile, profile::kLockstep) == 0; }

fdds::DataWriter* create_writer(Participant& participant, fdds::Topic* topic,
                                const TopicSpec& spec) {
  const char* profile =
      participant.realtime_streams() && is_lossless(spec) ? profile::kRealtime : spec.profile;
  fdds::DataWriterQos qos;
  if (participant.publisher()->get_datawriter_qos_from_profile(profile, qos) !=
      ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("no data_writer QoS profile '") + profile +
                   "' (topic " + spec.name + "); QoS file '" + participant.qos_source().file +
                   "'; set FASTRTPS_DEFAULT_PROFILES_FILE to config/qos/profiles.xml");
  fdds::DataWriter* writer =
      participant.publisher_for(spec)->create_datawriter_with_profile(topic, profile);
  if (writer == nullptr)
    throw DdsError(std::string("cannot create writer on ") + spec.name + " with profile " +
                   profile);
  return writer;
}

fdds::DataReader* create_reader(Participant& participant, fdds::Topic* topic,
                                const TopicSpec& spec, const char* profile,
                                fdds::DataReaderListener* listener) {
  const char* name = profile != nullptr ? profile : spec.profile;
  fdds::DataReaderQos qos;
  if (participant.subscriber()->get_datareader_qos_from_profile(name, qos) !=
      ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("no data_reader QoS profile '") + name + "' (topic " +
                   spec.name + "); QoS file '" + participant.qos_source().file +
                   "'; set FASTRTPS_DEFAULT_PROFILES_FILE to config/qos/profiles.xml");
  fdds::DataReader* reader = participant.subscriber_for(spec)->create_datareader_with_profile(
      topic, name, listener, fdds::StatusMask::all());
  if (reader == nullptr)
    throw DdsError(std::string("cannot create reader on ") + spec.name + " with profile " + name);
  return reader;
}

void delete_writer(Participant& participant, fdds::DataWriter* writer) {
  if (writer == nullptr) return;
  for (fdds::Publisher* p : {participant.publisher(), participant.stream_publisher()})
    if (p != nullptr && writer->get_publisher() == p) p->delete_datawriter(writer);
}

void flush_lossless(fdds::DataWriter* writer, const TopicSpec& spec) {
  if (writer == nullptr) return;
  fdds::PublicationMatchedStatus status;
  writer->get_publication_matched_status(status);
  if (status.current_count == 0) return;
  const auto t0 = std::chrono::steady_clock::now();
  if (writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(kFlushTimeoutS, 0)) ==
      ReturnCode_t::RETCODE_OK)
    return;
  spdlog::warn("{}: {} reader(s) had not acknowledged every sample {:.1f} s after the end; "
               "deleting the writer anyway (a reader may miss the last steps)",
               spec.name, status.current_count,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

void delete_reader(Participant& participant, fdds::DataReader* reader) {
  if (reader == nullptr) return;
  for (fdds::Subscriber* p : {participant.subscriber(), participant.stream_subscriber()})
    if (p != nullptr && reader->get_subscriber() == p) p->delete_datareader(reader);
}

bool wait_matched(const fdds::DataWriter* writer, const fdds::DataReader* reader, int count,
                  std::chrono::milliseconds timeout, const Waker* waker) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int current = 0;
    if (writer != nullptr) {
      fdds::PublicationMatchedStatus status;
      writer->get_publication_matched_status(status);
      current = status.current_count;
    } else if (reader != nullptr) {
      fdds::SubscriptionMatchedStatus status;
      reader->get_subscription_matched_status(status);
      current = status.current_count;
    }
    if (current >= count) return true;
    if ((waker != nullptr && waker->stop_requested()) ||
        std::chrono::steady_clock::now() >= deadline)
      return false;
    // Discovery takes milliseconds to seconds; polling at 10 ms costs nothing here.
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace detail
}  // namespace uvms::dds
