// The plant's input guard and hold law (pure, no DDS): verdicts, saturation to the
// configured limits, and a hold that brings the true plant to rest at its target.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <gtest/gtest.h>

#include <uvms/plant/model.hpp>

#include "safety.hpp"

namespace uvms::plant_service {
namespace {

using plant::Vec4;

TEST(InputGuard, AcceptsSaturatesAndRejects) {
  const Vec4 limit(10.0, 20.0, 5.0, 1.0);
  Vec4 out = Vec4::Constant(42.0);
  EXPECT_EQ(guardInput(Vec4(1.0, -2.0, 0.5, -0.0), limit, out), InputVerdict::kAccepted);
  EXPECT_EQ(out, Vec4(1.0, -2.0, 0.5, -0.0));
  EXPECT_TRUE(std::signbit(out[3]));  // bit-for-bit: -0.0 stays -0.0
  EXPECT_EQ(guardInput(Vec4(1e300, -2.0, -7.0, 1.0), limit, out), InputVerdict::kSaturated);
  EXPECT_EQ(out, Vec4(10.0, -2.0, -5.0, 1.0));
  out = Vec4::Constant(42.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(guardInput(Vec4(0.0, nan, 0.0, 0.0), limit, out), InputVerdict::kRejected);
  EXPECT_EQ(guardInput(Vec4(0.0, 0.0, -inf, 0.0), limit, out), InputVerdict::kRejected);
  EXPECT_EQ(out, Vec4::Constant(42.0)) << "a rejected input must not be written";
  GuardCounters c;
  c.count(InputVerdict::kAccepted);
  c.count(InputVerdict::kRejected);
  c.count(InputVerdict::kRejected);
  EXPECT_EQ(c.accepted, 1u);
  EXPECT_EQ(c.saturated, 0u);
  EXPECT_EQ(c.rejected, 2u);
}

/// Runs the hold law on the true plant for `seconds` from a moving state; returns the
/// largest |q - target| seen and leaves the final state in x.
double holdRun(const plant::PlantOptions& options, double seconds, plant::State& x) {
  const sim::Scenario s;  // default (paper) plant and nominal model, default safety
  HoldLaw hold(s.controller.nominal, s.safety);
  plant::Plant p(s.plant, options);
  x.q = Vec4(0.3, -0.2, 0.4, 1.0);
  x.qd = Vec4(0.5, -0.5, 0.3, -0.8);  // moving when the controller is lost
  hold.engage(x.q);
  const Vec4 target = x.q;
  const double dt = 0.004;
  double peak = 0.0;
  for (int k = 0; k * dt < seconds; ++k) {
    const Vec4 tau = hold.command(x);
    EXPECT_TRUE(tau.allFinite());
    EXPECT_TRUE((tau.cwiseAbs().array() <= s.safety.actuator_limit.array()).all());
    p.step(x, k * dt, dt, tau, Vec4::Zero());
    peak = std::max(peak, (x.q - target).cwiseAbs().maxCoeff());
  }
  std::printf("hold %s mass variation: peak |q - q_hold| %.3f, final |qd| %.3f\n",
              options.mass_variation ? "with" : "without", peak, x.qd.cwiseAbs().maxCoeff());
  return peak;
}

TEST(HoldLaw, BringsTheNominalPlantToRestNearTheTarget) {
  plant::PlantOptions options;
  options.mass_variation = false;  // the plant the law knows: it must come to rest
  plant::State x;
  const double peak = holdRun(options, 10.0, x);
  EXPECT_LT(x.qd.cwiseAbs().maxCoeff(), 0.01) << "not at rest: " << x.qd.transpose();
  EXPECT_LT(peak, 1.0);
}

TEST(HoldLaw, StaysBoundedOnTheTruePlant) {
  // The true link mass varies by +-10 kg (paper): the law does not know it, so the vehicle
  // sways around the target instead of resting; it must stay bounded.
  plant::State x;
  const double peak = holdRun(plant::PlantOptions(), 20.0, x);
  EXPECT_LT(peak, 1.0);
  EXPECT_LT(x.qd.cwiseAbs().maxCoeff(), 0.5);
}

TEST(HoldLaw, SaturatesAndStaysFiniteForAHugeError) {
  sim::SafetyConfig safety;
  safety.actuator_limit = Vec4(100.0, 100.0, 10.0, 10.0);
  const sim::Scenario s;
  HoldLaw hold(s.controller.nominal, safety);
  hold.engage(Vec4(1e6, -1e6, 0.0, 0.0));
  plant::State x;
  const Vec4 tau = hold.command(x);
  EXPECT_EQ(tau[0], 100.0);
  EXPECT_EQ(tau[1], -100.0);
  x.q[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(hold.command(x), Vec4::Zero()) << "a corrupt state must give zero thrust";
}

}  // namespace
}  // namespace uvms::plant_service
