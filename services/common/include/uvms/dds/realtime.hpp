#pragma once
/// @file Real-time scheduling of a service process: SCHED_FIFO priority and CPU affinity,
/// from the common options --rt-priority N and --cpu-affinity LIST of every service.
///
/// Applied once, after the command line is parsed and before the participant exists, to
/// every thread of the process (so the Fast DDS receive and event threads created later
/// inherit both: the wake-up path of a step runs on them). Not being permitted (no
/// CAP_SYS_NICE / RLIMIT_RTPRIO, a CPU outside the cgroup's set) is a warning, not a failure:
/// the service runs with the default scheduler. A malformed value is a usage error.
#include <string>
#include <vector>

namespace uvms::dds {

struct RealtimeOptions {
  int priority = 0;          ///< --rt-priority: SCHED_FIFO 1..99; 0 = leave the scheduler alone
  std::string cpu_affinity;  ///< --cpu-affinity: "0", "0,1", "0-3,6"; "" = leave it alone
};

/// "0-2,5" -> {0, 1, 2, 5} (sorted, unique). Throws std::invalid_argument with one line
/// naming the bad part and the allowed form (numbers 0..1023, ranges a-b with a <= b).
std::vector<int> parse_cpu_list(const std::string& text);

/// Checks the values without applying them (priority 0..99, a well-formed CPU list).
/// Throws std::invalid_argument with one line.
void validate_realtime(const RealtimeOptions& options);

/// What apply_realtime did.
struct RealtimeResult {
  bool priority_applied = false;
  bool affinity_applied = false;
  std::vector<std::string> warnings;  ///< one line each: what was not applied and why
  std::string summary;                ///< "SCHED_FIFO 50, cpus 0-1" / "default scheduler"
};

/// Applies the options to every thread of the calling process. Never throws for lack of
/// permission: see warnings. Call validate_realtime first.
RealtimeResult apply_realtime(const RealtimeOptions& options);

/// Logs the result (info line, plus one warning per warning) under the service's logger.
void log_realtime(const RealtimeResult& result);

}  // namespace uvms::dds
