#pragma once
/// @file Loop statistics in constant memory: a quantity [us] over the whole run (a
/// LogHistogram: count, mean and max exact, p50/p99 within 0.8 %) and over the current
/// telemetry window (exact, up to its preallocated capacity). add() never allocates.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/stats/log_histogram.hpp>

namespace uvms::runtime {

struct Percentiles {
  std::uint64_t count = 0;
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};

class SampleSet {
 public:
  explicit SampleSet(std::size_t window_capacity = 4096);
  void add(double us);
  /// Percentiles of the current window, then starts a new window (no allocation).
  Percentiles takeWindow();
  Percentiles run() const;
  std::uint64_t count() const { return run_.count(); }
  /// {count, mean_us, p50_us, p99_us, max_us} of the whole run.
  nlohmann::json json() const;

 private:
  stats::LogHistogram run_;
  std::vector<double> window_;
  std::size_t window_size_ = 0;
};

}  // namespace uvms::runtime
