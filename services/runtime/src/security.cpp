#include <uvms/runtime/security.hpp>

#include <cstdlib>
#include <filesystem>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include <uvms/runtime/participant.hpp>

namespace uvms::runtime {

namespace fs = std::filesystem;

std::string defaultIdentity(const std::string& participant_name) {
  const std::string ctl = "uvmsctl";
  if (participant_name.rfind(ctl, 0) == 0) return ctl;
  const std::string prefix = "uvms_";
  if (participant_name.rfind(prefix, 0) == 0 && participant_name.size() > prefix.size())
    return participant_name.substr(prefix.size());
  return participant_name;
}

SecuritySettings applySecurity(eprosima::fastdds::dds::DomainParticipantQos& qos,
                                const std::string& participant_name) {
  SecuritySettings s;
  const char* dir = std::getenv(kSecurityDirEnv);
  if (dir == nullptr || *dir == '\0') return s;
  const char* identity = std::getenv(kSecurityIdentityEnv);
  s.identity = (identity != nullptr && *identity != '\0') ? identity
                                                         : defaultIdentity(participant_name);
  std::error_code ec;
  const fs::path root = fs::absolute(dir, ec);
  s.dir = root.string();
  // Fast DDS takes file:// URIs with absolute paths.
  auto uri = [&](const fs::path& rel) {
    const fs::path p = root / rel;
    if (!fs::is_regular_file(p))
      throw DdsError("security: " + p.string() + " not found (identity '" + s.identity +
                     "' in " + kSecurityDirEnv + "=" + s.dir + "; set " +
                     kSecurityIdentityEnv + " or run tools/security/gen-credentials)");
    return "file://" + p.string();
  };
  const std::vector<std::pair<std::string, std::string>> props = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", uri("identity_ca.pem")},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(fs::path(s.identity) / "identity.pem")},
      {"dds.sec.auth.builtin.PKI-DH.private_key", uri(fs::path(s.identity) / "identity.key")},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", uri("permissions_ca.pem")},
      {"dds.sec.access.builtin.Access-Permissions.governance", uri("governance.p7s")},
      {"dds.sec.access.builtin.Access-Permissions.permissions",
       uri(fs::path(s.identity) / "permissions.p7s")},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  for (const auto& [name, value] : props) qos.properties().properties().emplace_back(name, value);
  if (!securityFixes().active)
    spdlog::warn("security: this executable does not export the Fast DDS 2.9.1 workarounds "
                 "(fastdds_security_fixes.cpp, docs/security.md): a pair of participants may "
                 "never connect, and every decoded message derives its key again");
  s.enabled = true;
  return s;
}

}  // namespace uvms::runtime
