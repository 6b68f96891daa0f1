// RMPF combination (eq. 46 with eq. 29's -delta_est), the blend ramp and step ordering.
#include <gtest/gtest.h>

#include <random>
#include <uvms/control/rmpf.hpp>

namespace {

using uvms::control::Reference;
using uvms::plant::State;
using uvms::plant::Vec4;
using uvms::rmpf::BlendRamp;
using uvms::rmpf::Compensation;
using uvms::rmpf::CompensationConfig;

TEST(BlendRamp, LinearBetweenStartAndEndClampedOutside) {
  const BlendRamp ramp{0.2, 1.0, 100, 40};
  EXPECT_EQ(ramp.at(-5), 0.2);
  EXPECT_EQ(ramp.at(99), 0.2);
  EXPECT_EQ(ramp.at(100), 0.2);
  EXPECT_DOUBLE_EQ(ramp.at(110), 0.2 + 0.8 * 10.0 / 40.0);
  EXPECT_DOUBLE_EQ(ramp.at(120), 0.6);
  EXPECT_EQ(ramp.at(140), 1.0);
  EXPECT_EQ(ramp.at(1000), 1.0);
  // Monotone with a constant slope in between.
  for (long k = 100; k < 140; ++k) {
    EXPECT_NEAR(ramp.at(k + 1) - ramp.at(k), 0.8 / 40.0, 1e-15) << k;
  }
  // Ramping down works the same way.
  const BlendRamp down{1.0, 0.0, 0, 4};
  EXPECT_DOUBLE_EQ(down.at(1), 0.75);
  EXPECT_EQ(down.at(4), 0.0);
}

TEST(BlendRamp, ZeroStepsSwitchesAtStartStep) {
  const BlendRamp jump{0.0, 1.0, 50, 0};
  EXPECT_EQ(jump.at(49), 0.0);
  EXPECT_EQ(jump.at(50), 1.0);
  EXPECT_EQ(jump.at(51), 1.0);
}

TEST(Combine, SubtractsTheWeightedTotal) {
  std::mt19937 rng(21u);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int k = 0; k < 50; ++k) {
    const Vec4 tau_mpc(u(rng), u(rng), u(rng), u(rng));
    Compensation c;
    c.delta_est = Vec4(u(rng), u(rng), u(rng), u(rng));
    c.u_fuzzy = Vec4(u(rng), u(rng), u(rng), u(rng));
    c.total = c.delta_est + c.u_fuzzy;
    const double w = (k % 5) / 4.0;
    const Vec4 tau = uvms::rmpf::combine(tau_mpc, c, w);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(tau(i), tau_mpc(i) - w * c.total(i));
  }
  Compensation c;
  c.total = Vec4(1.0, 2.0, 3.0, 4.0);
  EXPECT_EQ(uvms::rmpf::combine(Vec4::Zero(), c, 0.0), Vec4::Zero());
  EXPECT_EQ(uvms::rmpf::combine(Vec4::Zero(), c, 1.0), -c.total);
}

CompensationConfig testConfig() {
  CompensationConfig config;
  config.estimator.gain = Vec4::Constant(640.0);  // about 20 rad/s (docs/control.md §4)
  return config;
}

uvms::control::Actuation withheld(const Vec4& v) { return {Vec4::Zero(), v, false}; }

State randomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State x;
  x.q << u(rng), u(rng), u(rng), u(rng);
  x.qd << u(rng), u(rng), u(rng), u(rng);
  return x;
}

TEST(Compensator, OutputsTheEstimateBeforeTheUpdateAndBothOverloadsAgree) {
  std::mt19937 rng(22u);
  const CompensationConfig config = testConfig();
  uvms::rmpf::Compensator with_llt(config), self_factorising(config);
  const uvms::mpc::MpcLaw law(config.nominal, config.prediction_time);
  const Reference r;
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  Vec4 last = Vec4::Zero();
  for (int k = 0; k < 20; ++k) {
    const State x = randomState(rng);
    uvms::mpc::Workspace ws;
    Vec4 tau_mpc;
    law.compute(x, r, tau_mpc, ws);
    // The estimate this step would give at this state, before the step updates it.
    const Vec4 expected = with_llt.estimator().estimate(ws.model.M);
    const auto previous = withheld(k % 4 == 3 ? Vec4(u(rng), u(rng), u(rng), u(rng)) : Vec4::Zero());
    Compensation a, b;
    with_llt.step(x, r, previous, ws.model, 0.5, 1e-3, a);
    self_factorising.step(x, r, previous, 0.5, 1e-3, b);
    EXPECT_EQ(a.delta_est, expected) << k;
    EXPECT_EQ(a.total, a.delta_est + a.u_fuzzy);
    // Bitwise: the distributed compensator evaluates M^ itself.
    EXPECT_EQ(a.delta_est, b.delta_est);
    EXPECT_EQ(a.u_fuzzy, b.u_fuzzy);
    EXPECT_EQ(with_llt.estimator().shadow(), self_factorising.estimator().shadow());
    last = a.delta_est;
  }
  EXPECT_GT(last.norm(), 0.0);
  with_llt.reset();
  EXPECT_EQ(with_llt.estimator().estimate(uvms::plant::Mat4::Identity()), Vec4::Zero());
}

TEST(Controller, StepIsMpcThenCompensatorThenCombine) {
  std::mt19937 rng(23u);
  const CompensationConfig config = testConfig();
  uvms::rmpf::Controller controller(config);
  uvms::rmpf::Compensator compensator(config);
  const uvms::mpc::MpcLaw law(config.nominal, config.prediction_time);
  Reference r;
  r.q << 0.5, -0.3, 0.2, 0.4;
  for (int k = 0; k < 20; ++k) {
    const State x = randomState(rng);
    const double w = (k % 3) / 2.0;
    uvms::rmpf::ControlOutput out;
    const uvms::control::Actuation previous = withheld(Vec4::Constant(0.1 * k));
    controller.step(x, r, previous, w, 1e-3, out);
    uvms::mpc::Workspace ws;
    Vec4 tau_mpc;
    law.compute(x, r, tau_mpc, ws);
    Compensation c;
    compensator.step(x, r, previous, ws.model, w, 1e-3, c);
    EXPECT_EQ(out.tau_mpc, tau_mpc);
    EXPECT_EQ(out.compensation.total, c.total);
    EXPECT_EQ(out.tau, uvms::rmpf::combine(tau_mpc, c, w));
    EXPECT_EQ(out.weight, w);
  }
}

}  // namespace
