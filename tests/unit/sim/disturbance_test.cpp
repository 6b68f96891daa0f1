#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include <uvms/sim/disturbance.hpp>

namespace uvms::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

DisturbanceSpec spec(DisturbanceShape shape, double amplitude) {
  DisturbanceSpec s;
  s.id = "d";
  s.axis = plant::kLink;
  s.shape = shape;
  s.amplitude = amplitude;
  return s;
}

TEST(Disturbance, StepWindowStartAndDuration) {
  DisturbanceSpec s = spec(DisturbanceShape::kStep, 3.0);
  s.start = 2.0;
  s.duration = 1.5;
  s.offset = 0.5;
  EXPECT_EQ(s.at(1.999), 0.0);
  EXPECT_EQ(s.at(2.0), 3.5);  // the window includes its start
  EXPECT_EQ(s.at(3.49), 3.5);
  EXPECT_EQ(s.at(3.5), 0.0);  // and excludes its end
  s.duration = std::numeric_limits<double>::infinity();
  EXPECT_EQ(s.at(1e6), 3.5);
}

TEST(Disturbance, SineUsesLocalTimeFrequencyAndPhase) {
  DisturbanceSpec s = spec(DisturbanceShape::kSine, 10.0);
  s.frequency = 1.0 / (2.0 * kPi);  // 10 sin(1 t)
  EXPECT_NEAR(s.at(1.2), 10.0 * std::sin(1.2), 1e-12);
  s.phase = kPi / 2.0;  // 10 cos(t)
  EXPECT_NEAR(s.at(0.7), 10.0 * std::cos(0.7), 1e-12);
  s.start = 5.0;
  EXPECT_NEAR(s.at(5.0), 10.0, 1e-12);  // phase counts from the start
}

TEST(Disturbance, SquareEdges) {
  DisturbanceSpec s = spec(DisturbanceShape::kSquare, 10.0);
  s.frequency = 0.25;  // period 4 s
  s.start = 10.0;
  EXPECT_EQ(s.at(9.999), 0.0);
  EXPECT_EQ(s.at(10.0), 10.0);
  EXPECT_EQ(s.at(11.999), 10.0);
  EXPECT_EQ(s.at(12.0), -10.0);
  EXPECT_EQ(s.at(13.999), -10.0);
  EXPECT_EQ(s.at(14.0), 10.0);
}

TEST(Disturbance, RampSlope) {
  DisturbanceSpec s = spec(DisturbanceShape::kRamp, 2.0);  // 2 units per second
  s.start = 1.0;
  s.duration = 3.0;
  EXPECT_EQ(s.at(1.0), 0.0);
  EXPECT_NEAR(s.at(2.5), 3.0, 1e-12);
  EXPECT_NEAR((s.at(3.0) - s.at(2.0)) / 1.0, 2.0, 1e-12);
  EXPECT_EQ(s.at(4.0), 0.0);
}

TEST(Disturbance, PulseWidthAndPeriod) {
  DisturbanceSpec s = spec(DisturbanceShape::kPulse, 4.0);
  s.pulse_width = 0.2;
  s.frequency = 1.0;
  s.start = 0.5;
  EXPECT_EQ(s.at(0.5), 4.0);
  EXPECT_EQ(s.at(0.69), 4.0);
  EXPECT_EQ(s.at(0.71), 0.0);
  EXPECT_EQ(s.at(1.55), 4.0);  // next period
  EXPECT_EQ(s.at(1.75), 0.0);
  s.frequency = 0.0;  // single pulse
  EXPECT_EQ(s.at(0.6), 4.0);
  EXPECT_EQ(s.at(1.55), 0.0);
}

TEST(Disturbance, NoiseIsAPureFunctionOfTime) {
  DisturbanceSpec s = spec(DisturbanceShape::kNoise, 2.0);
  s.seed = 42;
  s.sample_rate = 50.0;
  std::vector<double> forward, backward;
  for (int k = 0; k < 500; ++k) forward.push_back(s.at(k * 0.003));
  for (int k = 499; k >= 0; --k) backward.push_back(s.at(k * 0.003));
  for (int k = 0; k < 500; ++k) EXPECT_EQ(forward[k], backward[499 - k]);
  // Held over each 1/sample_rate interval.
  EXPECT_EQ(s.at(0.1001), s.at(0.1199));
  EXPECT_NE(s.at(0.1001), s.at(0.1201));
  DisturbanceSpec other = s;
  other.seed = 43;
  int differ = 0;
  for (int k = 0; k < 100; ++k) differ += s.at(k * 0.02) != other.at(k * 0.02);
  EXPECT_GT(differ, 95);
}

TEST(Disturbance, NoiseStatistics) {
  const int n = 200000;
  double sum = 0.0, sum2 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double g = 3.0 * gaussianHash(7, k);
    sum += g;
    sum2 += g * g;
  }
  const double mean = sum / n;
  const double stdev = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.03);  // 5 standard errors of the mean
  EXPECT_NEAR(stdev, 3.0, 0.03);
}

TEST(Disturbance, ValidationNamesTheField) {
  DisturbanceSpec s = spec(DisturbanceShape::kSine, 1.0);
  EXPECT_NE(validate(s).find("frequency"), std::string::npos);
  s.frequency = 1.0;
  EXPECT_TRUE(validate(s).empty());
  s.duration = 0.0;
  EXPECT_EQ(validate(s).rfind("duration:", 0), 0u) << validate(s);
  s.duration = 1.0;
  s.amplitude = std::nan("");
  EXPECT_EQ(validate(s).rfind("amplitude:", 0), 0u);
  s.amplitude = 1.0;
  s.axis = 7;
  EXPECT_EQ(validate(s).rfind("axis:", 0), 0u);
  s.axis = 0;
  s.id.clear();
  EXPECT_EQ(validate(s).rfind("id:", 0), 0u);
  DisturbanceSpec p = spec(DisturbanceShape::kPulse, 1.0);
  EXPECT_EQ(validate(p).rfind("pulse_width:", 0), 0u);
  DisturbanceSpec n = spec(DisturbanceShape::kNoise, 1.0);
  n.sample_rate = -1.0;
  EXPECT_EQ(validate(n).rfind("sample_rate:", 0), 0u);
  int axis = -1;
  EXPECT_TRUE(parseAxis("pitch", axis));
  EXPECT_EQ(axis, plant::kPitch);
  EXPECT_FALSE(parseAxis("yaw", axis));
  DisturbanceShape shape;
  EXPECT_FALSE(parseShape("triangle", shape));
}

TEST(DisturbanceSchedule, AddClearAndSum) {
  DisturbanceSchedule sched;
  DisturbanceSpec a = spec(DisturbanceShape::kStep, 1.0);
  a.id = "a";
  a.axis = plant::kX;
  DisturbanceSpec b = a;
  b.id = "b";
  b.amplitude = 2.0;
  DisturbanceSpec c = a;
  c.id = "c";
  c.axis = plant::kLink;
  c.amplitude = 5.0;
  EXPECT_TRUE(sched.add(a).empty());
  EXPECT_TRUE(sched.add(b).empty());
  EXPECT_TRUE(sched.add(c).empty());
  EXPECT_FALSE(sched.add(a).empty());  // duplicate id
  DisturbanceSpec bad = a;
  bad.id = "bad";
  bad.duration = -1.0;
  EXPECT_FALSE(sched.add(bad).empty());
  EXPECT_EQ(sched.list().size(), 3u);
  EXPECT_EQ(sched.at(0.0), (Vec4() << 3.0, 0.0, 0.0, 5.0).finished());
  EXPECT_TRUE(sched.clear("b"));
  EXPECT_FALSE(sched.clear("b"));
  EXPECT_EQ(sched.at(0.0)[plant::kX], 1.0);
  EXPECT_EQ(sched.clearAxis(plant::kLink), 1);
  EXPECT_EQ(sched.at(0.0), (Vec4() << 1.0, 0.0, 0.0, 0.0).finished());
}

// The injector drops ended disturbances so its bounded list does not fill with history (a
// long soak would otherwise refuse new injections). Dropping them must not change
// any future value, bit for bit, and must keep the ones still running or still to come.
TEST(DisturbanceSchedule, RemoveEndedKeepsEveryFutureValue) {
  DisturbanceSchedule sched;
  auto make = [](const char* id, DisturbanceShape shape, double start, double duration) {
    DisturbanceSpec s;
    s.id = id;
    s.shape = shape;
    s.axis = plant::kZ;
    s.amplitude = 3.7;
    s.frequency = 1.3;
    s.start = start;
    s.duration = duration;
    return s;
  };
  ASSERT_TRUE(sched.add(make("ended", DisturbanceShape::kSine, 0.0, 1.0)).empty());
  ASSERT_TRUE(sched.add(make("running", DisturbanceShape::kSine, 0.5, 2.0)).empty());
  ASSERT_TRUE(sched.add(make("later", DisturbanceShape::kRamp, 4.0, 1.0)).empty());
  ASSERT_TRUE(sched.add(make("forever", DisturbanceShape::kStep, 0.2,
                             std::numeric_limits<double>::infinity())).empty());
  std::vector<Vec4> before;
  for (int k = 1000; k < 6000; ++k) before.push_back(sched.at(k * 1e-3));
  EXPECT_EQ(sched.removeEnded(0.999), 0);  // "ended" still acts at 0.999
  EXPECT_EQ(sched.removeEnded(1.0), 1);    // its window is [0, 1)
  ASSERT_EQ(sched.list().size(), 3u);
  EXPECT_EQ(sched.list()[0].id, "running");
  for (int k = 1000; k < 6000; ++k) ASSERT_EQ(sched.at(k * 1e-3), before[k - 1000]) << k;
  EXPECT_EQ(sched.removeEnded(5.0), 2);  // running [0.5, 2.5) and later [4, 5)
  ASSERT_EQ(sched.list().size(), 1u);
  EXPECT_EQ(sched.list()[0].id, "forever");
}

}  // namespace
}  // namespace uvms::sim
