#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <uvms/stats/log_histogram.hpp>

namespace uvms::stats {
namespace {

double exactQuantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::max(1.0, std::ceil(q * static_cast<double>(v.size()))));
  return v[rank - 1];
}

TEST(LogHistogram, EmptyIsAllZero) {
  LogHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.quantile(0.5), 0.0);
  EXPECT_EQ(h.max(), 0.0);
  EXPECT_EQ(h.mean(), 0.0);
}

TEST(LogHistogram, BucketsAreContiguousAndCentresInside) {
  // Every bucket's centre maps back to it, and the edges of a power of two are neighbours.
  for (std::size_t i = 1; i + 1 < LogHistogram::kBuckets; ++i)
    ASSERT_EQ(LogHistogram::index(LogHistogram::centre(i)), i) << i;
  EXPECT_EQ(LogHistogram::index(std::nextafter(2.0, 0.0)) + 1, LogHistogram::index(2.0));
  EXPECT_EQ(LogHistogram::index(0.0), 0u);
  EXPECT_EQ(LogHistogram::index(1e300), LogHistogram::kBuckets - 1);
}

// Heavy-tailed latencies like the loops' (log-normal around 300 us, a 1 % tail of ms).
TEST(LogHistogram, QuantilesWithinHalfABucketOfTheExactOnes) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> body(std::log(300.0), 0.4);
  std::exponential_distribution<double> tail(1.0 / 5000.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  LogHistogram h;
  std::vector<double> all;
  for (int i = 0; i < 200000; ++i) {
    const double v = u(rng) < 0.01 ? 1000.0 + tail(rng) : body(rng);
    h.add(v);
    all.push_back(v);
  }
  EXPECT_EQ(h.count(), all.size());
  EXPECT_EQ(h.max(), *std::max_element(all.begin(), all.end()));
  EXPECT_EQ(h.min(), *std::min_element(all.begin(), all.end()));
  for (double q : {0.01, 0.5, 0.9, 0.99, 0.999, 1.0}) {
    const double exact = exactQuantile(all, q);
    EXPECT_NEAR(h.quantile(q), exact, exact / 128.0 + 1e-12) << "q = " << q;
  }
}

TEST(LogHistogram, NegativeAndNaNCountAsZeroAndClearResets) {
  LogHistogram h;
  h.add(-5.0);
  h.add(std::nan(""));
  h.add(10.0);
  EXPECT_EQ(h.count(), 3u);
  EXPECT_EQ(h.min(), 0.0);
  EXPECT_EQ(h.quantile(0.5), 0.0);
  EXPECT_NEAR(h.quantile(1.0), 10.0, 10.0 / 128.0);
  h.clear();
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.max(), 0.0);
}

}  // namespace
}  // namespace uvms::stats
