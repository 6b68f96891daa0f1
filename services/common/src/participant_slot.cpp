#include "uvms/dds/participant_slot.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>
#include <filesystem>

namespace uvms::dds {

namespace {
// A port segment some live process still maps (its dead owner's peers do).
bool segment_held(const std::string& dir, const std::set<std::string>& in_use, std::uint32_t port) {
  const std::string name = "fastrtps_port" + std::to_string(port);
  std::error_code ec;
  return std::filesystem::exists(dir + "/" + name, ec) && in_use.count(name) > 0;
}
}  // namespace

int unused_participant_id(std::uint32_t domain, const PortNumbers& ports, const std::string& shm_dir,
                          const std::set<std::string>& shm_in_use,
                          const std::function<bool(int)>& busy) {
  // The domain's range ends where the next domain's multicast port begins.
  const std::uint32_t end = ports.base + ports.domain_gain * (domain + 1);
  for (std::uint32_t id = 0; ports.user(domain, id) < end && id < 1000; ++id) {
    if (segment_held(shm_dir, shm_in_use, ports.metatraffic(domain, id)) ||
        segment_held(shm_dir, shm_in_use, ports.user(domain, id)))
      continue;
    if (busy && busy(static_cast<int>(id))) continue;
    return static_cast<int>(id);
  }
  return -1;
}

int claim_participant_id(const std::string& dir, std::uint32_t domain, int id) {
  const std::string path =
      dir + "/uvms_participant_" + std::to_string(domain) + "_" + std::to_string(id) + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return -2;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const bool held = errno == EWOULDBLOCK;
    ::close(fd);
    return held ? -1 : -2;
  }
  return fd;
}

void release_participant_claim(int fd) {
  if (fd >= 0) ::close(fd);  // closing the only descriptor releases the flock
}

bool udp_port_in_use(std::uint32_t port) {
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

}  // namespace uvms::dds
