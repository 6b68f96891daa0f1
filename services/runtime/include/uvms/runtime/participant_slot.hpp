#pragma once
/// @file Which RTPS participant id a new participant takes on a host with shared memory.
#include <cstdint>
#include <functional>
#include <set>
#include <string>
#include <vector>

namespace uvms::runtime {

/// The RTPS port numbers of one domain (RTPS 9.6.1.1; Fast DDS's PortParameters).
struct PortNumbers {
  std::uint32_t base = 7400;        ///< PB
  std::uint32_t domain_gain = 250;  ///< DG
  std::uint32_t id_gain = 2;        ///< PG
  std::uint32_t d1 = 10;            ///< metatraffic unicast offset
  std::uint32_t d3 = 11;            ///< user unicast offset
  std::uint32_t metatraffic(std::uint32_t domain, std::uint32_t id) const {
    return base + domain_gain * domain + d1 + id_gain * id;
  }
  std::uint32_t user(std::uint32_t domain, std::uint32_t id) const {
    return base + domain_gain * domain + d3 + id_gain * id;
  }
};

/// Fast DDS gives a new participant the lowest id whose ports are free. After a kill -9
/// that is the dead participant's id: the restarted process resets the dead one's SHM port
/// segments ("Zombie. Reset the port") while every live peer still writes into its old
/// mapping of them, and hears nothing until its SHM watchdog condemns those ports, about
/// 2 s later (docs/reliability.md, "Restarts over shared memory").
///
/// This picks instead the lowest id whose two unicast port segments are either absent from
/// `shm_dir` or used by no process (`shm_in_use`: names of files some live process maps
/// or holds open, uvms::shm::names_in_use()), and which `busy(id)` (ids this process
/// holds, a UDP port in use) does not refuse. A segment nobody maps can be reset without
/// deafening anyone; one a live peer still maps (a participant that died moments ago)
/// cannot. -1 when no id in the domain's port range is free (the caller then leaves the
/// choice to Fast DDS).
int unusedParticipantId(std::uint32_t domain, const PortNumbers& ports, const std::string& shm_dir,
                          const std::set<std::string>& shm_in_use,
                          const std::function<bool(int)>& busy);

/// Claims `id` of `domain` for this process against every process sharing `dir` (the SHM
/// directory): an exclusive flock on <dir>/uvms_participant_<domain>_<id>.lock, held until
/// releaseParticipantClaim() or the process's end (kill -9 included). Without it, two
/// participants started at the same moment both found the same id free; Fast DDS then moved
/// one of them to other ports, and its logged id was wrong. The lock is on the file the path
/// names at the moment of the claim (a file unlinked by its releaser is not a claim).
/// Returns a Claim (fd >= 0), fd -1 when another holder has it, -2 when it cannot tell (the
/// directory is not writable: no claim, the caller goes on without).
struct ParticipantClaim {
  int fd = -2;
  std::string path;
};
ParticipantClaim claimParticipantId(const std::string& dir, std::uint32_t domain, int id);
/// Releases the claim and removes its lock file, so a normal run leaves nothing in `dir`.
void releaseParticipantClaim(const ParticipantClaim& claim);
/// Removes the claim files in `dir` of `domain` that no process holds (left by a killed
/// process); returns their names. A held claim is never touched.
std::vector<std::string> removeStaleClaims(const std::string& dir, std::uint32_t domain);

/// True when a live process of this host has a participant in `domain`: a participant-id
/// claim in `dir` that a process holds, one of the domain's SHM port files in `shm_in_use`,
/// or the UDP metatraffic port of participant id 0 bound (a UDP-only participant).
bool domainInUse(const std::string& dir, std::uint32_t domain, const PortNumbers& ports,
                 const std::set<std::string>& shm_in_use);

/// True when a UDP socket cannot bind `port` on every interface right now (another
/// participant, or anything else, holds it).
bool udpPortInUse(std::uint32_t port);

}  // namespace uvms::runtime
