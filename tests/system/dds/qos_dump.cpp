// Prints, one line per endpoint profile, the QoS Fast DDS actually parsed from the XML file
// selected by --qos (a comma-separated list; so a test can compare choices and check intended
// values).
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <uvms/runtime/endpoints.hpp>
#include <spdlog/spdlog.h>

using namespace uvms::runtime;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

const char* reliability(const fdds::ReliabilityQosPolicy& p) {
  return p.kind == fdds::RELIABLE_RELIABILITY_QOS ? "RELIABLE" : "BEST_EFFORT";
}
const char* durability(const fdds::DurabilityQosPolicy& p) {
  switch (p.kind) {
    case fdds::VOLATILE_DURABILITY_QOS: return "VOLATILE";
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS: return "TRANSIENT_LOCAL";
    default: return "OTHER";
  }
}
std::string history(const fdds::HistoryQosPolicy& p) {
  return p.kind == fdds::KEEP_ALL_HISTORY_QOS ? "KEEP_ALL" : "KEEP_LAST:" + std::to_string(p.depth);
}
std::string duration(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return "inf";
  if (d.nanosec == 0) return std::to_string(d.seconds) + ".0";
  char ns[16];
  std::snprintf(ns, sizeof ns, "%09u", static_cast<unsigned>(d.nanosec));  // 5 ms = .005000000
  return std::to_string(d.seconds) + "." + ns;
}
std::string limits(const fdds::ResourceLimitsQosPolicy& p) {
  return std::to_string(p.max_samples) + "/" + std::to_string(p.max_instances) + "/" +
         std::to_string(p.max_samples_per_instance) + "/" + std::to_string(p.allocated_samples);
}
const char* sharing(const fdds::DataSharingQosPolicy& p) {
  return p.kind() == fdds::OFF ? "OFF" : (p.kind() == fdds::ON ? "ON" : "AUTO");
}
const char* memory(eprosima::fastrtps::rtps::MemoryManagementPolicy_t m) {
  switch (m) {
    case eprosima::fastrtps::rtps::PREALLOCATED_MEMORY_MODE: return "PREALLOCATED";
    case eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE: return "PREALLOCATED_WITH_REALLOC";
    case eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE: return "DYNAMIC";
    default: return "DYNAMIC_REUSABLE";
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string qos_file;
  CLI::App app{"dump the parsed uvms QoS profiles"};
  app.add_option("--qos", qos_file)->required();
  CLI11_PARSE(app, argc, argv);
  // stdout is the dump, compared line by line (docker_lint.sh): no info log lines in it.
  spdlog::set_level(spdlog::level::warn);
  try {
    // A participant on an unused domain: needed for the publisher/subscriber profile API.
    ParticipantOptions popts;
    popts.domain_id = 231;
    popts.name = "uvms_qos_dump";
    popts.qos = splitQosList(qos_file, "--qos");
    Participant participant(popts);
    std::printf("files %s\n", participant.qosSource().describe().c_str());
    std::printf("participant transports=%s\n", participant.transportSummary().c_str());
    const auto& discovery = participant.native()->get_qos().wire_protocol().builtin.discovery_config;
    std::printf("participant discovery=%s servers=%zu\n",
                discovery.discoveryProtocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT ? "CLIENT"
                : discovery.discoveryProtocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::SIMPLE ? "SIMPLE"
                                                                                                    : "OTHER",
                discovery.m_DiscoveryServers.size());
    for (const auto& d : participant.native()->get_qos().transport().user_transports)
      if (const auto* shm =
              dynamic_cast<const eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(d.get()))
        std::printf("participant shm segment_size=%u port_queue_capacity=%u healthy_check_timeout_ms=%u\n",
                    shm->segment_size(), shm->port_queue_capacity(), shm->healthy_check_timeout_ms());
    const char* profiles[] = {profile::kLockstep, profile::kRealtime, profile::kStatus, profile::kRequest,
                              profile::kTelemetry, profile::kProgress, profile::kHeartbeat, profile::kBench};
    const auto readerOnly = [](const char*) { return false; };
    int missing = 0;
    for (const char* name : profiles) {
      fdds::DataWriterQos w;
      if (readerOnly(name)) {
        // no data_writer profile of this name
      } else if (participant.publisherFor(kHeartbeatTopic)->get_datawriter_qos_from_profile(name, w) != ReturnCode_t::RETCODE_OK) {
        std::printf("writer %s MISSING\n", name);
        ++missing;
      } else {
        std::printf("writer %s reliability=%s history=%s durability=%s deadline=%s "
                    "liveliness_lease=%s limits=%s memory=%s data_sharing=%s heartbeat=%s piggyback=%s\n",
                    name, reliability(w.reliability()), history(w.history()).c_str(),
                    durability(w.durability()), duration(w.deadline().period).c_str(),
                    duration(w.liveliness().lease_duration).c_str(),
                    limits(w.resource_limits()).c_str(), memory(w.endpoint().history_memory_policy),
                    sharing(w.data_sharing()),
                    duration(w.reliable_writer_qos().times.heartbeatPeriod).c_str(),
                    w.reliable_writer_qos().disable_heartbeat_piggyback ? "off" : "on");
      }
      fdds::DataReaderQos r;
      if (participant.subscriberFor(kHeartbeatTopic)->get_datareader_qos_from_profile(name, r) != ReturnCode_t::RETCODE_OK) {
        std::printf("reader %s MISSING\n", name);
        ++missing;
      } else {
        std::printf("reader %s reliability=%s history=%s durability=%s deadline=%s "
                    "liveliness_lease=%s limits=%s memory=%s data_sharing=%s\n",
                    name, reliability(r.reliability()), history(r.history()).c_str(),
                    durability(r.durability()), duration(r.deadline().period).c_str(),
                    duration(r.liveliness().lease_duration).c_str(),
                    limits(r.resource_limits()).c_str(), memory(r.endpoint().history_memory_policy),
                    sharing(r.data_sharing()));
      }
    }
    return missing == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qos_dump: %s\n", e.what());
    return 3;
  }
}
