#pragma once
/// @file DDS Security (Fast DDS 2.9 builtin plugins) from the environment: with
/// UVMS_DDS_SECURITY_DIR set, every participant authenticates (PKI-DH), is access
/// controlled (signed governance and permissions) and encrypts (AES-GCM-GMAC) with the
/// credentials of its identity in that folder (tools/security/gen-credentials writes it).
/// Unset: no security, nothing changes. See docs/security.md.
#include <cstdint>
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

/// The workarounds of two Fast DDS 2.9.1 security defects (fastdds_security_fixes.cpp,
/// docs/security.md): a discovery race that leaves a pair of participants deaf, and a
/// session key derived again for every decoded message.
struct SecurityFixes {
  bool active = false;                     ///< Fast DDS's calls reach this process's definitions
  std::uint64_t discovery_matches = 0;     ///< remote participants discovered (one at a time)
  std::uint64_t key_exchange_matches = 0;  ///< remote participants authenticated (one at a time)
  std::uint64_t session_keys_derived = 0;  ///< HMACs computed
  std::uint64_t session_keys_reused = 0;   ///< derivations answered from the per-thread cache
};
SecurityFixes securityFixes();

}  // namespace uvms::runtime
