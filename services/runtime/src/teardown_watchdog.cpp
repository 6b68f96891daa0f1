#include <uvms/runtime/teardown_watchdog.hpp>

#include <unistd.h>

#include <cstdio>

#include <spdlog/spdlog.h>

namespace uvms::runtime {

TeardownWatchdog::TeardownWatchdog(std::chrono::milliseconds bound, int exit_code)
    : thread_([this, bound, exit_code] {
        std::unique_lock<std::mutex> lock(mutex_);
        if (cv_.wait_for(lock, bound, [this] { return done_; })) return;
        spdlog::error("teardown still deleting DDS entities after {:.1f} s (a Fast DDS 2.9 lock-order "
                      "deadlock, docs/reliability.md): exiting with {} without it",
                      static_cast<double>(bound.count()) * 1e-3, exit_code);
        spdlog::default_logger()->flush();
        std::fflush(nullptr);
        _exit(exit_code);  // the stuck threads hold Fast DDS's locks: no destructors, no atexit
      }) {}

TeardownWatchdog::~TeardownWatchdog() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

}  // namespace uvms::runtime
