#pragma once
/// @file Which Fast DDS XML files a process loads. The QoS lives in two kinds of file
/// (config/qos/, docs/qos.md): the endpoint profiles, once, in endpoints.xml; and one
/// small file per transport and discovery choice (shm_udp.xml, the default; udp.xml;
/// discovery_client.xml), which defines the participant profile. A process loads the
/// endpoint file and one choice together (Fast DDS 2.9 takes several files through
/// DomainParticipantFactory::load_XML_profiles_file); nothing sets a QoS value in C++.
#include <string>
#include <vector>

namespace uvms::runtime {

/// Environment variable with the list (comma-separated) when --qos is not given; a process
/// started by uvms-launch inherits the launcher's.
inline constexpr const char* kQosFilesEnv = "UVMS_QOS_FILES";
inline constexpr const char* kEndpointsFile = "endpoints.xml";
/// Participant profile every transport file defines (as the default profile).
inline constexpr const char* kParticipantProfile = "uvms.participant";

/// The compiled-in default: <qos dir>/endpoints.xml and <qos dir>/shm_udp.xml.
std::vector<std::string> defaultQosFiles();

/// "a.xml,b.xml" -> {"a.xml", "b.xml"} (empty items refused: UsageError).
std::vector<std::string> splitQosList(const std::string& text, const std::string& source);

/// The files to load for `files`: as given, after endpoints.xml from the folder of the first
/// one (or the default folder) unless one of them is named endpoints.xml. So
/// `--qos config/qos/udp.xml` means "the endpoint profiles and the UDP choice".
std::vector<std::string> withEndpointFiles(const std::vector<std::string>& files);

/// What the process loaded.
struct QosSource {
  std::vector<std::string> files;
  bool participant_profile_found = false;
  /// "endpoints.xml + udp.xml" (file names only, for log lines).
  std::string describe() const;
};

/// Loads the files once per process (Fast DDS cannot unload profiles): a second call with
/// other files throws DdsError. Unsets FASTRTPS_DEFAULT_PROFILES_FILE first, so Fast DDS
/// does not load a second copy of the same profiles behind our back. Throws DdsError
/// naming the file that is missing or does not parse.
QosSource loadQos(const std::vector<std::string>& files);

}  // namespace uvms::runtime
