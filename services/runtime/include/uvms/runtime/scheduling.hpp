#pragma once
/// @file CPU scheduling of a process: SCHED_FIFO priority, CPU affinity and, for the
/// services off the critical path, a nice value (--rt-priority, --cpu-affinity,
/// --offpath-nice of every service; docs/performance.md, "Scheduling").
///
/// Applied once, after the command line is parsed and before the participant exists, to
/// every thread of the process, so the Fast DDS threads created afterwards inherit it (the
/// critical path of a step runs on them). Not being permitted is a warning, not a failure:
/// the process runs with the default scheduler. A malformed value is a usage error.
#include <string>
#include <vector>

namespace uvms::runtime {

struct SchedulingOptions {
  int rt_priority = 0;       ///< SCHED_FIFO 1..99 for the critical path; 0 = default scheduler
  std::string cpu_affinity;  ///< "0", "0,1", "0-3,6"; "" = every CPU
  int offpath_nice = 0;      ///< nice 0..19 of the services off the critical path
};

/// Where a service sits: on the step's critical path (state -> compensation -> command ->
/// state) or off it (reference and disturbance publish ahead; supervisor, recorder follow).
enum class Path { kCritical, kOffPath };

/// "0-2,5" -> {0, 1, 2, 5} (sorted, unique). Throws std::invalid_argument with one line.
std::vector<int> parseCpuList(const std::string& text);

/// What applyScheduling did.
struct SchedulingResult {
  std::vector<std::string> warnings;  ///< one line each: what was not applied and why
  std::string summary;                ///< "SCHED_FIFO 20, cpus 0-1" / "default scheduler, nice 10"
};

/// Applies the options to every thread of the calling process, as fits `path`: the
/// critical path gets --rt-priority; off the path, --rt-priority N gives SCHED_FIFO
/// max(1, N - 10) (below every critical thread, above everything else) and
/// --offpath-nice applies when there is no real-time priority. Never throws for lack of
/// permission: see warnings.
SchedulingResult applyScheduling(const SchedulingOptions& options, Path path);

}  // namespace uvms::runtime
