#pragma once
/// @file The running launcher's domain, written where uvmsctl finds it, so an operator's
/// commands reach the run without choosing a domain (docs/launch.md, "Which domain").
/// Plain POSIX, no DDS: uvms-launch writes it, the tools' option parser reads it.
#include <cstdint>
#include <optional>
#include <string>

namespace uvms::runtime {

/// Environment variable naming the folder of the file (tests give each run its own).
inline constexpr const char* kStateDirEnv = "UVMS_STATE_DIR";

/// $UVMS_STATE_DIR/current-run, else $XDG_RUNTIME_DIR/uvms-rmpf/current-run, else
/// /tmp/uvms-rmpf-<uid>/current-run.
std::string currentRunFile();

struct CurrentRun {
  std::uint32_t domain = 0;
  long pid = 0;     ///< the launcher's pid
  std::string out;  ///< its run folder
};

/// Writes (atomically) this process as the current run; false if the file cannot be written.
bool writeCurrentRun(std::uint32_t domain, const std::string& out);
/// Removes the file if it still names this process (a newer launcher's stays).
void removeCurrentRun();
/// The current run, if the file parses and its launcher is still alive.
std::optional<CurrentRun> readCurrentRun();

}  // namespace uvms::runtime
