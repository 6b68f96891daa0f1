#pragma once
/// @file Fast DDS statistics topics for every participant, switched by one environment
/// variable (docs/monitoring.md): UVMS_DDS_STATISTICS unset, "" or "0" = off; "1" or "all" =
/// every statistics topic Fast DDS Monitor shows; otherwise a ';'-separated list of topic
/// aliases (HISTORY_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC;...). Enabled through the
/// statistics DomainParticipant API, so a Fast DDS built without FASTDDS_STATISTICS is
/// reported (RETCODE_UNSUPPORTED) instead of silently publishing nothing.
/// Header-only: included by participant.cpp only.
#include <cstdlib>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/statistics/dds/domain/DomainParticipant.hpp>
#include <fastdds/statistics/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/statistics/topic_names.hpp>

namespace uvms::runtime {

namespace statistics_detail {
namespace st = eprosima::fastdds::statistics;
inline const std::vector<std::pair<const char*, const char*>>& topics() {
  static const std::vector<std::pair<const char*, const char*>> all{
      {"HISTORY_LATENCY_TOPIC", st::HISTORY_LATENCY_TOPIC},
      {"NETWORK_LATENCY_TOPIC", st::NETWORK_LATENCY_TOPIC},
      {"PUBLICATION_THROUGHPUT_TOPIC", st::PUBLICATION_THROUGHPUT_TOPIC},
      {"SUBSCRIPTION_THROUGHPUT_TOPIC", st::SUBSCRIPTION_THROUGHPUT_TOPIC},
      {"RTPS_SENT_TOPIC", st::RTPS_SENT_TOPIC},
      {"RTPS_LOST_TOPIC", st::RTPS_LOST_TOPIC},
      {"RESENT_DATAS_TOPIC", st::RESENT_DATAS_TOPIC},
      {"HEARTBEAT_COUNT_TOPIC", st::HEARTBEAT_COUNT_TOPIC},
      {"ACKNACK_COUNT_TOPIC", st::ACKNACK_COUNT_TOPIC},
      {"NACKFRAG_COUNT_TOPIC", st::NACKFRAG_COUNT_TOPIC},
      {"GAP_COUNT_TOPIC", st::GAP_COUNT_TOPIC},
      {"DATA_COUNT_TOPIC", st::DATA_COUNT_TOPIC},
      {"PDP_PACKETS_TOPIC", st::PDP_PACKETS_TOPIC},
      {"EDP_PACKETS_TOPIC", st::EDP_PACKETS_TOPIC},
      {"DISCOVERY_TOPIC", st::DISCOVERY_TOPIC},
      {"SAMPLE_DATAS_TOPIC", st::SAMPLE_DATAS_TOPIC},
      {"PHYSICAL_DATA_TOPIC", st::PHYSICAL_DATA_TOPIC},
  };
  return all;
}
}  // namespace statistics_detail

/// The statistics topic names UVMS_DDS_STATISTICS asks for (empty = off). Throws
/// std::invalid_argument with one line naming the bad entry and what is allowed.
inline std::vector<std::string> statisticsTopicsFromEnv() {
  const char* env = std::getenv("UVMS_DDS_STATISTICS");
  const std::string value = env == nullptr ? "" : env;
  std::vector<std::string> out;
  if (value.empty() || value == "0") return out;
  const auto& all = statistics_detail::topics();
  if (value == "1" || value == "all") {
    for (const auto& t : all) out.emplace_back(t.second);
    return out;
  }
  std::stringstream ss(value);
  std::string item;
  while (std::getline(ss, item, ';')) {
    if (item.empty()) continue;
    bool found = false;
    for (const auto& t : all) {
      if (item == t.first || item == t.second) {
        out.emplace_back(t.second);
        found = true;
      }
    }
    if (!found) {
      std::string names;
      for (const auto& t : all) names += std::string(names.empty() ? "" : ", ") + t.first;
      throw std::invalid_argument("UVMS_DDS_STATISTICS: '" + item +
                                  "' is not a statistics topic (allowed: 0, 1, all, or a "
                                  "';'-separated list of " + names + ")");
    }
  }
  return out;
}

/// Enables the statistics DataWriters UVMS_DDS_STATISTICS asks for on participant. Returns
/// how many; throws std::runtime_error (one line) when this Fast DDS cannot.
inline std::size_t enableStatisticsFromEnv(eprosima::fastdds::dds::DomainParticipant* participant) {
  const std::vector<std::string> wanted = statisticsTopicsFromEnv();
  if (wanted.empty()) return 0;
  namespace st = eprosima::fastdds::statistics;
  auto* sp = st::dds::DomainParticipant::narrow(participant);
  if (sp == nullptr)
    throw std::runtime_error("UVMS_DDS_STATISTICS: this Fast DDS has no statistics participant "
                             "(built without FASTDDS_STATISTICS); unset the variable");
  for (const auto& topic : wanted) {
    const auto rc = sp->enable_statistics_datawriter(topic, st::dds::STATISTICS_DATAWRITER_QOS);
    if (rc == eprosima::fastrtps::types::ReturnCode_t::RETCODE_UNSUPPORTED)
      throw std::runtime_error("UVMS_DDS_STATISTICS: this Fast DDS library was built without "
                               "FASTDDS_STATISTICS (enable_statistics_datawriter is unsupported); "
                               "unset the variable");
    if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("UVMS_DDS_STATISTICS: cannot enable the statistics writer of " +
                               topic + " (return code " + std::to_string(rc()) + ")");
  }
  return wanted.size();
}

}  // namespace uvms::runtime
