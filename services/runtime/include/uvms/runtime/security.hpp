#pragma once
/// @file DDS Security (Fast DDS 2.9 builtin plugins) from the environment: with
/// UVMS_DDS_SECURITY_DIR set, every participant authenticates (PKI-DH), is access
/// controlled (signed governance and permissions) and encrypts (AES-GCM-GMAC) with the
/// credentials of its identity in that folder (tools/security/gen-credentials writes it).
/// Unset: no security, nothing changes. See docs/security.md.
#include <string>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace uvms::runtime {

inline constexpr const char* kSecurityDirEnv = "UVMS_DDS_SECURITY_DIR";
inline constexpr const char* kSecurityIdentityEnv = "UVMS_DDS_IDENTITY";

/// Identity a participant of this name uses when UVMS_DDS_IDENTITY is unset:
/// "uvms_<service>" -> "<service>", "uvmsctl_<command>" -> "uvmsctl", else the name.
std::string defaultIdentity(const std::string& participant_name);

/// What applySecurity() did: enabled=false when UVMS_DDS_SECURITY_DIR is unset or empty.
struct SecuritySettings {
  bool enabled = false;
  std::string dir;       ///< absolute credentials folder
  std::string identity;  ///< subfolder holding identity.pem, identity.key, permissions.p7s
};

/// Adds the builtin security plugin properties to qos when UVMS_DDS_SECURITY_DIR is set.
/// Throws DdsError (one line naming the missing file and the variables) when a credential
/// file is missing: a process asked to run secured never falls back to running open.
SecuritySettings applySecurity(eprosima::fastdds::dds::DomainParticipantQos& qos,
                                const std::string& participant_name);

}  // namespace uvms::runtime
