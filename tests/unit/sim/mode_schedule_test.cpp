// Times to steps: rounding, and saturation so that no time overflows (a mode request for
// t = 1e308 must not come out as a step in the past).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <uvms/sim/mode_schedule.hpp>

namespace uvms::sim {
namespace {

TEST(StepOfTime, RoundsToTheNearestStep) {
  EXPECT_EQ(stepOfTime(0.0, 1e-3), 0);
  EXPECT_EQ(stepOfTime(10.0, 1e-3), 10000);
  EXPECT_EQ(stepOfTime(0.0014, 1e-3), 1);
  EXPECT_EQ(stepOfTime(0.0016, 1e-3), 2);
  EXPECT_EQ(blendSteps(0.5, 1e-3), 500);
}

TEST(StepOfTime, SaturatesInsteadOfOverflowing) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(stepOfTime(1e308, 1e-3), kNeverStep);
  EXPECT_EQ(stepOfTime(9.3e15, 1e-3), kNeverStep);  // 9.3e18 steps: past the range of long
  EXPECT_EQ(stepOfTime(inf, 1e-3), kNeverStep);
  EXPECT_EQ(stepOfTime(std::nan(""), 1e-3), kNeverStep);
  EXPECT_EQ(stepOfTime(-1e308, 1e-3), std::numeric_limits<long>::min());
  EXPECT_EQ(stepOfTime(9.2e15, 1e-3), std::lround(9.2e18));  // still in range: exact
  EXPECT_EQ(blendSteps(1e300, 1e-3), kNeverStep);
}

}  // namespace
}  // namespace uvms::sim
