#include "uvms/runtime/participant_slot.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>
#include <filesystem>

namespace uvms::runtime {

namespace {
// A port segment some live process still maps (its dead owner's peers do).
bool segmentHeld(const std::string& dir, const std::set<std::string>& in_use, std::uint32_t port) {
  const std::string name = "fastrtps_port" + std::to_string(port);
  std::error_code ec;
  return std::filesystem::exists(dir + "/" + name, ec) && in_use.count(name) > 0;
}
}  // namespace

int unusedParticipantId(std::uint32_t domain, const PortNumbers& ports, const std::string& shm_dir,
                          const std::set<std::string>& shm_in_use,
                          const std::function<bool(int)>& busy) {
  // The domain's range ends where the next domain's multicast port begins.
  const std::uint32_t end = ports.base + ports.domain_gain * (domain + 1);
  for (std::uint32_t id = 0; ports.user(domain, id) < end && id < 1000; ++id) {
    if (segmentHeld(shm_dir, shm_in_use, ports.metatraffic(domain, id)) ||
        segmentHeld(shm_dir, shm_in_use, ports.user(domain, id)))
      continue;
    if (busy && busy(static_cast<int>(id))) continue;
    return static_cast<int>(id);
  }
  return -1;
}

namespace {
std::string claimPrefix(std::uint32_t domain) { return "uvms_participant_" + std::to_string(domain) + "_"; }

// An exclusive flock on the file at path that is still the file at path once locked (the
// previous holder may have unlinked it between our open and our flock). fd >= 0, -1 held
// by another, -2 cannot tell.
int lockPath(const std::string& path) {
  for (int attempt = 0; attempt < 8; ++attempt) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) return -2;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const bool held = errno == EWOULDBLOCK;
      ::close(fd);
      return held ? -1 : -2;
    }
    struct stat locked {}, named {};
    if (::fstat(fd, &locked) == 0 && ::stat(path.c_str(), &named) == 0 &&
        locked.st_ino == named.st_ino && locked.st_dev == named.st_dev)
      return fd;
    ::close(fd);  // unlinked (or replaced) under us: try the file the path names now
  }
  return -2;
}
}  // namespace

ParticipantClaim claimParticipantId(const std::string& dir, std::uint32_t domain, int id) {
  ParticipantClaim c;
  c.path = dir + "/" + claimPrefix(domain) + std::to_string(id) + ".lock";
  c.fd = lockPath(c.path);
  return c;
}

void releaseParticipantClaim(const ParticipantClaim& claim) {
  if (claim.fd < 0) return;
  ::unlink(claim.path.c_str());  // while holding the lock: a waiter then sees a stale inode
  ::close(claim.fd);
}

std::vector<std::string> removeStaleClaims(const std::string& dir, std::uint32_t domain) {
  std::vector<std::string> removed;
  std::error_code ec;
  const std::string prefix = claimPrefix(domain);
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || name.size() < 5 || name.substr(name.size() - 5) != ".lock") continue;
    const int fd = lockPath(e.path().string());
    if (fd < 0) continue;  // held by a live process (or cannot tell): not ours to remove
    ::unlink(e.path().c_str());
    ::close(fd);
    removed.push_back(name);
  }
  return removed;
}

bool domainInUse(const std::string& dir, std::uint32_t domain, const PortNumbers& ports,
                 const std::set<std::string>& shm_in_use) {
  const std::uint32_t first = ports.base + ports.domain_gain * domain;
  for (std::uint32_t port = first; port < first + ports.domain_gain; ++port)
    if (shm_in_use.count("fastrtps_port" + std::to_string(port)) > 0) return true;
  std::error_code ec;
  const std::string prefix = claimPrefix(domain);
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.path().filename().string().rfind(prefix, 0) != 0) continue;
    const int fd = ::open(e.path().c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;
    const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
    ::close(fd);  // releases the probe's shared lock
    if (held) return true;
  }
  return udpPortInUse(ports.metatraffic(domain, 0));
}

bool udpPortInUse(std::uint32_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;  // cannot tell: let Fast DDS find out
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool in_use =
      ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0 && errno == EADDRINUSE;
  ::close(fd);
  return in_use;
}

}  // namespace uvms::runtime
