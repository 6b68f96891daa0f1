// The plant's progress stream: which states go out on it, and how far ahead of the
// controllers the publishers stay (runtime/progress.hpp).
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include <uvms/runtime/progress.hpp>

namespace uvms::runtime {
namespace {

// The steps a plant publishes on the progress stream for the states it publishes.
std::vector<std::uint64_t> sent(const std::vector<std::uint64_t>& states, std::uint64_t period, std::uint64_t n) {
  std::vector<std::uint64_t> out;
  for (std::uint64_t k : states)
    if (progressDue(k, !out.empty(), out.empty() ? 0 : out.back(), period, n)) out.push_back(k);
  return out;
}

TEST(Progress, PeriodIsHalfTheDefaultLookahead) {
  EXPECT_EQ(progressPeriod(true, 0.0), 4u);       // lockstep: lookahead 8
  EXPECT_EQ(progressPeriod(false, 1000.0), 4u);   // 8 ms at 1 kHz
  EXPECT_EQ(progressPeriod(false, 500.0), 2u);    // 4 steps of 2 ms
  EXPECT_EQ(progressPeriod(false, 100.0), 1u);    // every state: 8 ms is one step
  EXPECT_EQ(progressPeriod(false, 10000.0), 4u);  // 8 ms is 80 steps, capped at the lookahead 8
}

TEST(Progress, StartEveryPeriodAndTheFinalState) {
  std::vector<std::uint64_t> all;
  for (std::uint64_t k = 0; k <= 10; ++k) all.push_back(k);
  EXPECT_EQ(sent(all, 4, 10), (std::vector<std::uint64_t>{0, 4, 8, 10}));
  EXPECT_EQ(sent(all, 1, 10), all);
}

// A real-time pause skips steps: the next state after the gap goes out, not the next
// multiple of the period.
TEST(Progress, AGapInTheStatesSendsTheFirstStateAfterIt) {
  EXPECT_EQ(sent({0, 1, 2, 3, 9, 10, 11, 12, 13, 14}, 4, 100), (std::vector<std::uint64_t>{0, 9, 13}));
}

// Lockstep cannot reach progress j + P without the inputs of steps up to j + P - 1, which
// a publisher answering progress j writes only if it runs at least P steps ahead.
TEST(Progress, AheadIsNeverShorterThanOnePeriod) {
  EXPECT_EQ(aheadSteps(true, 0.0, 8), 8u);
  EXPECT_EQ(aheadSteps(true, 0.0, 48), 48u);
  EXPECT_EQ(aheadSteps(true, 0.0, 1), 4u);
  EXPECT_EQ(aheadSteps(false, 1000.0, 8), 8u);
  EXPECT_EQ(aheadSteps(false, 1000.0, 2), 4u);
  EXPECT_EQ(aheadSteps(false, 100.0, 8), 1u);
  for (const double rate : {50.0, 100.0, 250.0, 500.0, 1000.0, 2000.0})
    for (std::uint64_t w = 1; w <= 48; ++w) EXPECT_GE(aheadSteps(false, rate, w), progressPeriod(false, rate));
}

}  // namespace
}  // namespace uvms::runtime
