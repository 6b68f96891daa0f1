#pragma once
/// @file A bound on the last part of a process's life. Fast DDS 2.9 can deadlock while it
/// deletes readers and the participant (its event thread waits for the PDP lock that a
/// participant removal holds while it waits for that thread; docs/reliability.md, "Open
/// defects"). By then a service's results are written, so a teardown that has not ended
/// within its bound logs one line and ends the process with the exit code it would have
/// returned, instead of hanging the run.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace uvms::runtime {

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

}  // namespace uvms::runtime
