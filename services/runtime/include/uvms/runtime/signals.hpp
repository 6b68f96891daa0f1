#pragma once
/// @file SIGINT, SIGTERM and SIGHUP as a stop request. Construct a SignalWatcher first in
/// main: it blocks the three signals in the calling thread, so every thread created afterwards
/// (Fast DDS's included) inherits the mask, and one thread of its own waits for them.
#include <atomic>
#include <functional>
#include <thread>

namespace uvms::runtime {

/// Set once a stop was requested for this process (a signal, or requestStop()); ends the
/// lossless writers' retries.
bool stopRequested();
void requestStop();

class SignalWatcher {
 public:
  /// on_signal runs in the watcher's thread after the process stop flag is set.
  explicit SignalWatcher(std::function<void()> on_signal = nullptr);
  ~SignalWatcher();
  SignalWatcher(const SignalWatcher&) = delete;
  SignalWatcher& operator=(const SignalWatcher&) = delete;
  /// The signal that requested the stop, 0 if none.
  int signalReceived() const { return signal_.load(); }

 private:
  std::function<void()> on_signal_;
  std::atomic<bool> quit_{false};
  std::atomic<int> signal_{0};
  std::thread thread_;
};

}  // namespace uvms::runtime
