#pragma once
/// @file DDS domain ids for tests, from one allocator for every test on the machine: a test
/// process claims a block of kDomainsPerTest consecutive ids by flock on one file per block,
/// held until it exits, so tests of concurrent ctest runs (several checkouts, -j2) never
/// share a domain. tests/support/with_domains claims the same blocks for shell tests.
/// The block's owner also removes what dead processes left in /dev/shm for its domains, when
/// it claims the block and when it exits: a test that kills a service (or a child killed at
/// its timeout) leaves Fast DDS ports that nothing else would remove.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <sys/stat.h>

#include <uvms/runtime/shm.hpp>

namespace uvms::testing {

inline constexpr int kFirstDomain = 10;
inline constexpr int kDomainsPerTest = 4;
/// Blocks end at 229: ids above 232 map to no valid UDP port with the default port formula.
inline constexpr int kDomainBlocks = (230 - kFirstDomain) / kDomainsPerTest;

/// Removes the leftovers of dead processes in domains base .. base + kDomainsPerTest - 1
/// (only files whose owner's lock nobody holds: a live run is never touched).
inline void removeShmLeftovers(int base) {
  for (int d = base; d < base + kDomainsPerTest; ++d) uvms::shm::removeLeftovers(static_cast<std::uint32_t>(d));
}

/// First id of this process's block: $UVMS_TEST_DOMAIN when a wrapper claimed it, else one
/// claimed here (first free block from one picked by pid). Throws when every block is held.
inline int claimedBase() {
  static const int base = [] {
    if (const char* env = std::getenv("UVMS_TEST_DOMAIN"); env != nullptr && *env != '\0')
      return std::atoi(env);
    const char* dir_env = std::getenv("UVMS_TEST_DOMAIN_DIR");
    const std::string dir = dir_env != nullptr && *dir_env != '\0' ? dir_env : "/tmp/uvms-test-domains";
    ::mkdir(dir.c_str(), 01777);
    for (int i = 0; i < kDomainBlocks; ++i) {
      const int block = (static_cast<int>(::getpid()) + i) % kDomainBlocks;
      const std::string file = dir + "/block-" + std::to_string(block);
      const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
      if (fd < 0) continue;
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {  // fd kept: the claim lasts until exit
        removeShmLeftovers(kFirstDomain + block * kDomainsPerTest);
        return kFirstDomain + block * kDomainsPerTest;
      }
      ::close(fd);
    }
    throw std::runtime_error("every DDS domain block for tests in " + dir + " is claimed");
  }();
  // Children are reaped by then (a test's Child kills what is left when it goes out of scope).
  static const bool clean_at_exit = std::atexit([] { removeShmLeftovers(claimedBase()); }) == 0;
  (void)clean_at_exit;
  return base;
}

/// Domain `slot` (0..kDomainsPerTest-1) of this test process.
inline int domain(int slot = 0) {
  if (slot < 0 || slot >= kDomainsPerTest)
    throw std::out_of_range("test domain slot " + std::to_string(slot) + " (allowed 0.." +
                            std::to_string(kDomainsPerTest - 1) + ")");
  return claimedBase() + slot;
}

}  // namespace uvms::testing
