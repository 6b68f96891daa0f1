#pragma once
/// @file Fixed-size log-linear histogram for loop durations: run-long percentiles in
/// constant memory (keeping every sample grows a 1 kHz loop by about 1 MiB per minute). Hand-written rather than a library because Debian 12 has
/// no HdrHistogram for C++, and add() must neither allocate nor take a lock (it runs in
/// the control loop).
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace uvms::stats {

/// Non-negative values (e.g. [us]) in buckets of relative width 1/kSubBuckets per power of
/// two, from kMin to kMax; below kMin in the first bucket, above kMax in the last. A
/// percentile is within half a bucket, i.e. 1/128 = 0.8 % relative (count, min, max and
/// mean are exact). 40 powers x 64 = 2560 buckets, 20 KiB, allocated with the object.
class LogHistogram {
 public:
  static constexpr int kSubBuckets = 64;
  static constexpr int kMinExp = -10;  ///< kMin = 2^-10 ~ 0.001
  static constexpr int kMaxExp = 30;   ///< kMax = 2^30 ~ 1.07e9
  static constexpr std::size_t kBuckets = static_cast<std::size_t>(kMaxExp - kMinExp) * kSubBuckets;

  LogHistogram() { clear(); }

  void clear() {
    counts_.fill(0);
    count_ = 0;
    sum_ = 0.0;
    min_ = std::numeric_limits<double>::infinity();
    max_ = 0.0;
  }

  /// Adds one value; NaN and negative values count as 0. Allocates nothing.
  void add(double v) {
    if (!(v >= 0.0)) v = 0.0;
    ++counts_[index(v)];
    ++count_;
    sum_ += v;
    if (v < min_) min_ = v;
    if (v > max_) max_ = v;
  }

  std::uint64_t count() const { return count_; }
  double max() const { return count_ == 0 ? 0.0 : max_; }
  double min() const { return count_ == 0 ? 0.0 : min_; }
  double mean() const { return count_ == 0 ? 0.0 : sum_ / static_cast<double>(count_); }

  /// Nearest-rank q-quantile, q in [0, 1]: the centre of the bucket holding the sample of
  /// rank ceil(q n), clamped to [min, max] (the lowest bucket, values below kMin: min).
  /// 0 when empty.
  double quantile(double q) const {
    if (count_ == 0) return 0.0;
    const double r = std::ceil(q * static_cast<double>(count_));
    const std::uint64_t rank = r < 1.0 ? 1 : static_cast<std::uint64_t>(r);
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      seen += counts_[i];
      if (seen >= rank) return i == 0 ? min_ : clamp(centre(i));  // bucket 0 holds min
    }
    return max_;
  }

  /// Bucket of v (exposed for tests).
  static std::size_t index(double v) {
    if (!(v >= std::ldexp(1.0, kMinExp))) return 0;
    int e = 0;
    const double m = std::frexp(v, &e);  // v = m 2^e, m in [0.5, 1)
    const int power = e - 1 - kMinExp;    // v in [2^(e-1), 2^e)
    if (power >= kMaxExp - kMinExp) return kBuckets - 1;
    const int sub = static_cast<int>((m - 0.5) * 2.0 * kSubBuckets);
    return static_cast<std::size_t>(power) * kSubBuckets + static_cast<std::size_t>(sub);
  }
  /// Centre of bucket i.
  static double centre(std::size_t i) {
    const int power = static_cast<int>(i / kSubBuckets);
    const int sub = static_cast<int>(i % kSubBuckets);
    return std::ldexp(1.0 + (sub + 0.5) / kSubBuckets, power + kMinExp);
  }

 private:
  double clamp(double v) const { return v < min_ ? min_ : (v > max_ ? max_ : v); }

  std::array<std::uint64_t, kBuckets> counts_{};
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
  double min_ = 0.0;
  double max_ = 0.0;
};

}  // namespace uvms::stats
