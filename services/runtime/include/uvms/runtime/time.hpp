#pragma once
/// @file Time as the runtime reads it: CLOCK_MONOTONIC nanoseconds for loops and latencies,
/// the wall clock only for reports that overlay several processes.
#include <cstdint>
#include <ctime>

namespace uvms::runtime {

inline constexpr std::int64_t kNsPerSec = 1000000000;

inline std::int64_t monoNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

/// CLOCK_REALTIME [ns] (heartbeats) and [s] (stats files).
inline std::uint64_t wallNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}
inline double unixSeconds() { return static_cast<double>(wallNs()) * 1e-9; }

inline double usBetween(std::int64_t a_ns, std::int64_t b_ns) { return static_cast<double>(b_ns - a_ns) * 1e-3; }

}  // namespace uvms::runtime
