#include <uvms/runtime/signals.hpp>

#include <pthread.h>
#include <signal.h>

#include <ctime>

namespace uvms::runtime {

namespace {
std::atomic<bool> g_stop{false};
}

bool stopRequested() { return g_stop.load(std::memory_order_relaxed); }
void requestStop() { g_stop.store(true); }

SignalWatcher::SignalWatcher(std::function<void()> on_signal) : on_signal_(std::move(on_signal)) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);  // a closed terminal: stop cleanly, never leave shared memory behind
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this, set] {
    // sigtimedwait, so the destructor can end the thread without sending a signal.
    const timespec period{0, 100 * 1000 * 1000};
    while (!quit_.load()) {
      const int sig = sigtimedwait(&set, nullptr, &period);
      if (sig > 0) {
        signal_.store(sig);
        requestStop();
        if (on_signal_) on_signal_();
      }
    }
  });
}

SignalWatcher::~SignalWatcher() {
  quit_.store(true);
  if (thread_.joinable()) thread_.join();
}

}  // namespace uvms::runtime
