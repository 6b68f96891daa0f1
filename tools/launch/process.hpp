#pragma once
/// @file Child processes of uvms-launch: posix_spawn into their own process group, output
/// to a log file, reaped without blocking, signalled by group.
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace uvms::launch {

using Clock = std::chrono::steady_clock;

struct Child {
  std::string name;               ///< service name ("plant", "recorder", ...)
  std::vector<std::string> argv;  ///< argv[0] is the executable path
  std::string log;                ///< stdout + stderr go here
  pid_t pid = -1;
  bool running = false;
  bool exited = false;   ///< reaped
  int exit_code = -1;    ///< when it exited normally
  int term_signal = 0;   ///< when a signal killed it
  Clock::time_point started{};
  Clock::time_point ended{};
  Clock::time_point term_sent_at{};
  bool term_sent = false;
  bool kill_sent = false;
  int restarts = 0;               ///< times it was started again after a crash
  bool restart_pending = false;   ///< crashed; starts again at restart_at
  Clock::time_point restart_at{};
  long max_rss_kb = 0;    ///< peak resident set size (wait4 rusage), once reaped
  double cpu_user_s = 0;  ///< user CPU time, once reaped
  double cpu_sys_s = 0;   ///< system CPU time, once reaped
  bool ok() const { return exited && term_signal == 0 && exit_code == 0; }
};

/// Spawns child (its own process group, SIGINT/SIGTERM default and unblocked, env =
/// this process's environment with `env` overrides). Returns an errno-style message on
/// failure, empty on success.
std::string spawn(Child& child, const std::vector<std::pair<std::string, std::string>>& env);

/// Reaps child if it has exited (non-blocking). True if it is (now) reaped.
bool reap(Child& child);

/// Sends sig to the child's process group (no-op once reaped).
void signalGroup(Child& child, int sig);

/// "exit 0", "exit 3", "signal 9 (SIGKILL)", "running".
std::string describe(const Child& child);

/// Blocks SIGINT, SIGTERM and SIGCHLD in this thread; waitSignal then takes them.
void blockSignals();
/// Waits at most timeout for SIGINT/SIGTERM/SIGCHLD; returns the signal or 0.
int waitSignal(std::chrono::milliseconds timeout);

}  // namespace uvms::launch
