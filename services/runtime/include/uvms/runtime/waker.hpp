#pragma once
/// @file How a tool's thread (uvmsctl, the tests' peers) waits for what a queue-mode Reader
/// stored (endpoints.hpp), and the containers those readers store into. The services do not
/// wait this way: their inputs are joined in the event loop of process.hpp.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

namespace uvms::runtime {

/// Wakes a waiting thread when one of its readers stored something it is waiting for, or
/// when a stop was requested. The waitFor predicate is evaluated by notify() too, so a
/// sample the thread is not waiting for does not wake it.
class Waker {
 public:
  /// Called by listeners after they stored a sample (never while holding a reader lock).
  void notify() {
    bool wake = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++generation_;
      // One waiter with a predicate: wake only if it holds. Otherwise (wait_any, or more
      // than one waiting thread) wake every waiter.
      if (waiters_ > 0) wake = waiters_ > 1 || ready_ == nullptr || ready_(ready_arg_);
    }
    if (wake) {
      ++wakes_;
      cv_.notify_all();
    }
  }
  /// Sets the stop flag and wakes every waiter (from the signal thread or anywhere).
  void requestStop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_.store(true);
    }
    cv_.notify_all();
  }
  bool stopRequested() const { return stop_.load(); }

  /// Waits until ready() is true, a stop is requested or timeout passes; returns ready().
  /// ready() is evaluated under this waker's lock, by this thread and by notify() in a
  /// listener's thread while this one waits. It may read inbox state (Reader::latest,
  /// queued, counters) and the waiting loop's own variables (the loop is blocked here), but
  /// must not call into DDS (matched(), write(), ...): listeners notify while Fast DDS holds
  /// its reader lock, so that would invert the lock order.
  template <class Pred>
  bool waitFor(std::chrono::nanoseconds timeout, Pred ready) {
    std::unique_lock<std::mutex> lock(mutex_);
    Registration reg(*this, &call<Pred>, &ready);
    cv_.wait_for(lock, timeout, [&] { return stop_.load() || ready(); });
    return ready();
  }
  /// Waits for any notification (or stop) after the call, at most timeout. Returns true
  /// if woken by a notification or stop, false on timeout.
  bool waitAny(std::chrono::nanoseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    Registration reg(*this, nullptr, nullptr);
    const std::uint64_t seen = generation_;
    return cv_.wait_for(lock, timeout, [&] { return stop_.load() || generation_ != seen; });
  }
  /// Threads waiting now (wait_for or wait_any).
  int waiters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return waiters_;
  }
  /// Notifications that woke a waiter (the others were filtered by its predicate).
  std::uint64_t wakes() const { return wakes_.load(); }
  /// Every notification.
  std::uint64_t notifications() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return generation_;
  }

 private:
  using ReadyFn = bool (*)(const void*);
  template <class Pred>
  static bool call(const void* pred) {
    return (*static_cast<const Pred*>(pred))();
  }
  // Registered under mutex_ for the duration of one wait (the predicate lives on the
  // waiting thread's stack); removed under mutex_ before the wait returns.
  struct Registration {
    Registration(Waker& w, ReadyFn fn, const void* arg) : w_(w) {
      if (++w_.waiters_ == 1) {
        w_.ready_ = fn;
        w_.ready_arg_ = arg;
      }
    }
    // Any waiter leaving clears the predicate: a remaining waiter is then woken by every
    // notification (never by a predicate that has gone out of scope).
    ~Registration() {
      --w_.waiters_;
      w_.ready_ = nullptr;
      w_.ready_arg_ = nullptr;
    }
    Waker& w_;
  };

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
  int waiters_ = 0;
  ReadyFn ready_ = nullptr;
  const void* ready_arg_ = nullptr;
  std::atomic<std::uint64_t> wakes_{0};
  std::atomic<bool> stop_{false};
};

/// Latest sample per vehicle_id. Flat storage reserved up front, so steady-state
/// updates copy into an existing slot and allocate nothing. Not thread-safe by itself
/// (the owning reader locks).
template <class T>
class LatestBox {
 public:
  explicit LatestBox(std::size_t expected_keys = 8) { slots_.reserve(expected_keys); }
  void store(std::uint32_t key, const T& sample) {
    for (auto& slot : slots_) {
      if (slot.first == key) {
        slot.second = sample;
        ++updates_;
        return;
      }
    }
    slots_.emplace_back(key, sample);
    ++updates_;
  }
  bool get(std::uint32_t key, T& out) const {
    for (const auto& slot : slots_) {
      if (slot.first == key) {
        out = slot.second;
        return true;
      }
    }
    return false;
  }
  std::size_t size() const { return slots_.size(); }
  /// Total number of stores, to tell "new since I last looked" cheaply.
  std::uint64_t updates() const { return updates_; }

 private:
  std::vector<std::pair<std::uint32_t, T>> slots_;
  std::uint64_t updates_ = 0;
};

/// Fixed-capacity FIFO (ring buffer, storage allocated once). push() refuses when full
/// instead of overwriting: the reader then leaves samples in DDS (reliable back-pressure)
/// rather than dropping them. Not thread-safe by itself (the owning reader locks).
template <class T>
class BoundedFifo {
 public:
  explicit BoundedFifo(std::size_t capacity) : ring_(capacity == 0 ? 1 : capacity) {}
  std::size_t capacity() const { return ring_.size(); }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == ring_.size(); }
  bool push(const T& sample) {
    if (full()) return false;
    ring_[(head_ + size_) % ring_.size()] = sample;
    ++size_;
    return true;
  }
  bool pop(T& out) {
    if (empty()) return false;
    out = ring_[head_];
    head_ = (head_ + 1) % ring_.size();
    --size_;
    return true;
  }
  const T* front() const { return empty() ? nullptr : &ring_[head_]; }

 private:
  std::vector<T> ring_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace uvms::runtime
