#pragma once
/// @file The one exit-code table of every uvms-rmpf program: the six services, the
/// recorder, uvmsctl and uvms-launch. A number means the same thing in all of them
/// (docs/launch.md); a program uses the codes that apply to it.
namespace uvms::runtime {

enum ExitCode : int {
  kExitOk = 0,           ///< done, or stopped on request (SIGINT/SIGTERM)
  kExitFailed = 1,       ///< runtime error; uvms-launch: a process failed or needed SIGKILL
  kExitUsage = 2,        ///< bad argument, environment or configuration; nothing was started
  kExitNoAnswer = 3,     ///< nobody answered in time (uvmsctl), peers missing (services)
  kExitRejected = 4,     ///< the service that answered refused the request (uvmsctl)
  kExitShmLeftover = 5,  ///< uvms-launch: every process exited 0 but left shared memory
  kExitStalled = 6,      ///< uvms-launch: no new step recorded for --stall-timeout
  kExitTimeout = 7,      ///< uvms-launch: --timeout passed before the run ended
  kExitCannotStart = 8,  ///< uvms-launch: an executable is missing or cannot be spawned
};

/// "ok", "failed", "usage", ... (for logs and reports).
const char* exitCodeName(int code);

}  // namespace uvms::runtime
