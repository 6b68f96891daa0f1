#pragma once
/// @file The files a run keeps in /dev/shm, and the removal of those a dead process left
/// (plain POSIX, no DDS: uvms-launch links it too). Fast DDS marks each of its shared-memory
/// segments and ports as in use with a flock on a companion "_el"/"_sl" file while the
/// owner lives (the rule `fastdds shm clean` applies); our participant-id claims are flocks
/// too (participant_slot.hpp). So a file whose lock nobody holds belongs to a dead process,
/// whichever PID namespace it lived in, and removing it can never hurt a live run.
#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace uvms::shm {

/// Names (relative to /dev/shm) of the files some process visible in /proc maps or holds
/// open. A process in another PID namespace that shares /dev/shm is not visible.
std::set<std::string> namesInUse();

/// The uvms-rmpf and Fast DDS files in dir (fastrtps_*, sem.fastrtps_*, uvms_participant_*).
std::vector<std::string> runFiles(const std::string& dir = "/dev/shm");

/// Of `names`, those that may belong to DDS domain `domain`: every segment file, the port
/// files (fastrtps_port<P>, its _el/_sl and sem. mutex) whose port lies in the domain's range
/// 7400 + 250 * domain .. + 249 (RTPS port formula, default parameters), and the
/// participant-id claims of the domain.
std::vector<std::string> ofDomain(const std::vector<std::string>& names, std::uint32_t domain);

/// Of `names`, those a dead process left: a segment or port whose lock file nobody holds,
/// with its companions, a claim nobody holds, a file without any lock that no visible
/// process uses.
std::vector<std::string> leftByDeadProcesses(const std::vector<std::string>& names,
                                             const std::string& dir = "/dev/shm");

/// The Fast DDS segments (fastrtps_<id>, not ports) process `pid` maps now, from
/// /proc/<pid>/maps; empty when it is gone. A segment's name ties it to no domain, so a
/// launcher learns which are its children's this way.
std::set<std::string> segmentsMappedBy(int pid);

/// Of `names`, the port files and claims, and the segments (with their companions) in
/// `ours`: what a run may be blamed for. Another run's killed process leaves segments too.
std::vector<std::string> attributable(const std::vector<std::string>& names, const std::set<std::string>& ours);

/// Removes leftByDeadProcesses(ofDomain(runFiles(dir), domain), dir) and returns what it
/// removed. Used by uvms-launch before a run and after a run whose processes were killed.
std::vector<std::string> removeLeftovers(std::uint32_t domain, const std::string& dir = "/dev/shm");

}  // namespace uvms::shm
