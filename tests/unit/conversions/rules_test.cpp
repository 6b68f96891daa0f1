// The rule set of each IDL type (no DDS): non-finite values, the scenario's physical ranges,
// enum values and ramps that exist. A finite command or force of any size is valid: the
// plant saturates it.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include <uvms/conversions/rules.hpp>

namespace uvms::conversions {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

TEST(SampleRules, PhysicalRangesComeFromTheScenario) {
  const sim::Scenario sc;  // the paper vehicle: 400 N thrust and disturbance in X, F = 5 kg/m
  const Limits l = limitsOf(sc);
  EXPECT_NEAR(l.speed[0], 2.0 * std::sqrt(800.0 / 5.0), 1e-9);
  EXPECT_NEAR(l.position[0], l.speed[0] * sc.duration, 1e-9);
  EXPECT_EQ(l.force[3], 2.0 * (200.0 + 200.0));
  ::uvms::PlantState s;
  EXPECT_FALSE(check(s, l));
  s.q({l.initial[0] + l.position[0] * 1.01, 0.0, 0.0, 0.0});
  EXPECT_EQ(check(s, l), Reject::kOutOfRange);
  s.q({0.0, 0.0, 0.0, 0.0});
  s.qd({0.0, l.speed[1] * 1.01, 0.0, 0.0});
  EXPECT_EQ(check(s, l), Reject::kOutOfRange);
  s.qd({0.0, 0.0, 0.0, 0.0});
  s.tau_applied({401.0, 0.0, 0.0, 0.0});  // more than the actuators can apply
  EXPECT_EQ(check(s, l), Reject::kOutOfRange);
  s.tau_applied({0.0, kNan, 0.0, 0.0});
  EXPECT_EQ(check(s, l), Reject::kNonFinite);
  EXPECT_FALSE(check(s, l) == std::nullopt);
}

TEST(SampleRules, CommandsAndForcesOfAnySizeAreValidTheirWeightsAndModesNot) {
  const Limits l = limitsOf(sim::Scenario());
  ::uvms::ActuatorCommand c;
  c.tau({1e308, -1e308, 0.0, 0.0});
  c.weight(1.0);
  EXPECT_FALSE(check(c, l));
  c.weight(7.0);
  EXPECT_EQ(check(c, l), Reject::kOutOfRange);
  c.weight(0.0);
  c.mode(static_cast<::uvms::Mode>(9));
  EXPECT_EQ(check(c, l), Reject::kOutOfRange);
  ::uvms::DisturbanceApplied d;
  d.force({1e308, 0.0, 0.0, 0.0});
  EXPECT_FALSE(check(d, l));
  ::uvms::Compensation comp;
  comp.total({2.0 * 800.0 + 1.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(check(comp, l), Reject::kOutOfRange);
}

TEST(SampleRules, AStatusNeedsModesThatExistAndRampsInOrderWithinZeroAndOne) {
  ::uvms::SupervisorStatus s;
  s.mode(::uvms::MODE_RMPF);
  s.blend_to(1.0);
  s.switch_step(10);
  s.prev_switch_step(0);
  EXPECT_FALSE(check(s));
  s.blend_from(-0.5);
  EXPECT_EQ(check(s), Reject::kOutOfRange);
  s.blend_from(0.0);
  s.prev_blend_to(3.0);
  EXPECT_EQ(check(s), Reject::kOutOfRange);
  s.prev_blend_to(0.0);
  s.prev_switch_step(11);
  EXPECT_EQ(check(s), Reject::kOutOfRange);
  s.prev_switch_step(0);
  s.previous_mode(static_cast<::uvms::Mode>(7));
  EXPECT_EQ(check(s), Reject::kOutOfRange);
  s.previous_mode(::uvms::MODE_MPC);
  s.weight(kNan);
  EXPECT_EQ(check(s), Reject::kNonFinite);
}

}  // namespace
}  // namespace uvms::conversions
