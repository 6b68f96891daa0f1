#include <uvms/runtime/qos.hpp>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <sstream>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <uvms/runtime/options.hpp>
#include <uvms/runtime/participant.hpp>

namespace uvms::runtime {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
std::string qosDir() {
#ifdef UVMS_DEFAULT_QOS_DIR
  return UVMS_DEFAULT_QOS_DIR;
#else
  return "config/qos";
#endif
}
}  // namespace

std::vector<std::string> defaultQosFiles() {
  return {qosDir() + "/" + kEndpointsFile, qosDir() + "/shm_udp.xml"};
}

std::vector<std::string> splitQosList(const std::string& text, const std::string& source) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty())
      throw UsageError(source + ": '" + text + "' has an empty file name (a comma-separated list of XML files)");
    out.push_back(item);
  }
  if (out.empty() || text.back() == ',')
    throw UsageError(source + ": '" + text + "' is not a comma-separated list of XML files");
  return out;
}

std::vector<std::string> withEndpointFiles(const std::vector<std::string>& files) {
  for (const auto& f : files)
    if (fs::path(f).filename() == kEndpointsFile) return files;
  std::vector<std::string> out;
  const fs::path beside = files.empty() ? fs::path() : fs::path(files.front()).parent_path() / kEndpointsFile;
  std::error_code ec;
  out.push_back(!beside.empty() && fs::is_regular_file(beside, ec) ? beside.string()
                                                                    : qosDir() + "/" + kEndpointsFile);
  out.insert(out.end(), files.begin(), files.end());
  return out;
}

std::string QosSource::describe() const {
  std::string s;
  for (const auto& f : files) s += (s.empty() ? "" : " + ") + fs::path(f).filename().string();
  return s.empty() ? "none" : s;
}

QosSource loadQos(const std::vector<std::string>& files) {
  static std::mutex mutex;
  static bool loaded = false;
  static std::vector<std::string> loaded_files;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded) {
    if (files != loaded_files)
      throw DdsError("QoS files '" + QosSource{files, false}.describe() + "' requested but '" +
                     QosSource{loaded_files, false}.describe() + "' are already loaded in this process");
  } else {
    for (const auto& f : files) {
      std::error_code ec;
      if (!fs::is_regular_file(f, ec)) throw DdsError("QoS file not found: " + f);
    }
    ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles();  // Fast DDS's own defaults first (DEFAULT_FASTRTPS_PROFILES.xml)
    for (const auto& f : files)
      if (factory->load_XML_profiles_file(f) != ReturnCode_t::RETCODE_OK)
        throw DdsError("Fast DDS could not load the QoS profiles in '" + f +
                       "' (a malformed file, or a profile another listed file defines too)");
    loaded = true;
    loaded_files = files;
  }
  QosSource source;
  source.files = loaded_files;
  fdds::DomainParticipantQos qos;
  source.participant_profile_found =
      fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
          kParticipantProfile, qos) == ReturnCode_t::RETCODE_OK;
  return source;
}

}  // namespace uvms::runtime
