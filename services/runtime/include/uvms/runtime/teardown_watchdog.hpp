#pragma once
/// @file A bound on the last part of a process's life. Fast DDS 2.9 can deadlock while it
/// deletes readers and the participant (its event thread waits for the PDP lock that a
/// participant removal holds while it waits for that thread; docs/reliability.md, "Open
/// defects"). By then a service's results are written, so a teardown that has not ended
/// within its bound logs one line and ends the process with the exit code it would have
/// returned, instead of hanging the run.
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

namespace uvms::runtime {

/// Deleting a process's readers, writers and participant: 5 x the launcher's default
/// --grace (2 s), which a healthy process meets from SIGTERM to exit.
inline constexpr std::chrono::milliseconds kTeardownBound{10000};

class TeardownWatchdog {
 public:
  /// Arms the bound; the destructor (the teardown done) disarms it.
  TeardownWatchdog(std::chrono::milliseconds bound, int exit_code);
  ~TeardownWatchdog();
  TeardownWatchdog(const TeardownWatchdog&) = delete;
  TeardownWatchdog& operator=(const TeardownWatchdog&) = delete;

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

/// The exit code of a runtime client's command (uvmsctl, test tools). Made by the command's
/// `return code;`, so before its locals (readers, writers, participant) are deleted: those
/// deletions run under kTeardownBound with that code. Destroying it (in main) disarms it.
class BoundedExit {
 public:
  BoundedExit(int code) : BoundedExit(code, kTeardownBound) {}  // NOLINT: implicit, `return code;`
  BoundedExit(int code, std::chrono::milliseconds bound)
      : code_(code), bound_(std::make_unique<TeardownWatchdog>(bound, code)) {}
  int code() const { return code_; }

 private:
  int code_;
  std::unique_ptr<TeardownWatchdog> bound_;
};

}  // namespace uvms::runtime
