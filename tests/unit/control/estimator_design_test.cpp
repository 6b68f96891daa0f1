// Estimator gain design from a bandwidth and the sampled-loop check (docs/control.md §4).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include <uvms/control/estimator_design.hpp>

namespace {

using namespace uvms::estimator;

constexpr double kK1 = 10.0 / 3.0;  // t_d = 1 s
constexpr double kK2 = 2.5;

TEST(EstimatorDesign, AxisLoopIsPsiLowerRow) {
  const AxisLoop l = axisLoop(kK1, kK2, 1.0, 1.0);
  EXPECT_DOUBLE_EQ(l.b, 0.15);
  EXPECT_NEAR(l.c, 0.26, 1e-15);
  const AxisLoop w = axisLoop(kK1, kK2, 2.0, 0.5);
  EXPECT_DOUBLE_EQ(w.b, 0.3);
  EXPECT_DOUBLE_EQ(w.c, (2.0 / kK1 + 0.5) / (2.0 * kK2));
}

TEST(EstimatorDesign, PolesAreTheRootsOfTheThirdOrderPolynomial) {
  const AxisLoop l = axisLoop(kK1, kK2, 1.0, 1.0);
  for (double g : {1.0, 50.0, 640.0, 5000.0}) {
    const auto p = continuousPoles(l, g);
    // Vieta: sum = -K2 whatever the gain (the estimator cannot add damping), product = -g b.
    EXPECT_NEAR((p[0] + p[1] + p[2]).real(), -kK2, 1e-9) << g;
    EXPECT_NEAR((p[0] * p[1] * p[2]).real(), -g * l.b, 1e-6 * g) << g;
    for (const auto& s : p) {
      const auto v = s * s * s + kK2 * s * s + (kK1 + g * l.c) * s + g * l.b;
      EXPECT_LT(std::abs(v), 1e-6 * (1.0 + g)) << g;
      EXPECT_LT(s.real(), 0.0);
    }
  }
  // The gamma = 50 loop of this project's earlier rule: -0.489, -1.006 +- 3.787j.
  const auto p = continuousPoles(l, 50.0);
  double real_pole = 0.0;
  for (const auto& s : p)
    if (std::abs(s.imag()) < 1e-9) real_pole = s.real();
  EXPECT_NEAR(real_pole, -0.489, 1e-3);
}

TEST(EstimatorDesign, GainForBandwidthInvertsBandwidthAtHalfPower) {
  const AxisLoop l = axisLoop(kK1, kK2, 1.0, 1.0);
  for (double bw : {0.1, 0.3, 0.5, 3.0, 5.0, 10.0, 20.0, 40.0, 60.0}) {
    const double g = gainForBandwidth(l, bw);
    EXPECT_NEAR(bandwidthOf(l, g), bw, 1e-6 * bw) << bw;
    EXPECT_NEAR(estimateGain(l, g, bw), 1.0 / std::sqrt(2.0), 1e-6) << bw;
    EXPECT_LT(estimateGain(l, g, 1.5 * bw), 1.0 / std::sqrt(2.0)) << bw;
  }
  // Monotone: more gain, more bandwidth.
  double previous = 0.0;
  for (double g = 0.01; g < 1e5; g *= 1.3) {
    const double bw = bandwidthOf(l, g);
    EXPECT_GE(bw, previous) << g;
    previous = bw;
  }
  EXPECT_THROW(gainForBandwidth(l, 0.0), std::invalid_argument);
  EXPECT_THROW(gainForBandwidth(l, -1.0), std::invalid_argument);
  EXPECT_THROW(gainForBandwidth(l, 1.0), std::invalid_argument);  // inside the jump
}

TEST(EstimatorDesign, SampledLoopLosesDecayAsTheGainGrowsAndTheLimitsBracketIt) {
  const AxisLoop l = axisLoop(kK1, kK2, 1.0, 1.0);
  const double dt = 1e-3;
  const SampledLoop slow = sampledLoop(l, 10.0, dt);
  EXPECT_LT(slow.spectral_radius, 1.0);
  EXPECT_NEAR(slow.retained_decay, 1.0, 0.01);  // far from the sampling limit
  const SamplingLimits lim = samplingLimits(l, dt);
  EXPECT_GT(lim.stable_bandwidth, lim.rule_bandwidth);
  const double g_rule = gainForBandwidth(l, lim.rule_bandwidth);
  EXPECT_NEAR(sampledLoop(l, g_rule, dt).retained_decay, kMinRetainedDecay, 0.01);
  EXPECT_LT(sampledLoop(l, gainForBandwidth(l, 0.99 * lim.stable_bandwidth), dt).spectral_radius, 1.0);
  EXPECT_GT(sampledLoop(l, gainForBandwidth(l, 1.01 * lim.stable_bandwidth), dt).spectral_radius, 1.0);
  // A coarser period admits less: the limit scales about as 1/sqrt(dt).
  const SamplingLimits coarse = samplingLimits(l, 4.0 * dt);
  EXPECT_NEAR(coarse.rule_bandwidth / lim.rule_bandwidth, 0.5, 0.1);
}

TEST(EstimatorDesign, MarginsOfTheMpcAloneAndWithTheEstimate) {
  const AxisLoop l = axisLoop(kK1, kK2, 1.0, 1.0);
  // Negligible gain: the MPC loop K2 s + K1 over s^2 (the s^3 factor cancels the tiny
  // integral part), crossover where w^4 = K2^2 w^2 + K1^2.
  const LoopMargins mpc = loopMargins(l, 1e-9);
  const double wc = std::sqrt(0.5 * (kK2 * kK2 + std::sqrt(std::pow(kK2, 4) + 4 * kK1 * kK1)));
  EXPECT_NEAR(mpc.crossover, wc, 1e-3);
  EXPECT_NEAR(mpc.phase_margin, std::atan2(kK2 * wc, kK1), 1e-3);
  // A faster estimate: higher crossover, smaller delay margin, less damping.
  const LoopMargins fast = loopMargins(l, gainForBandwidth(l, 20.0));
  EXPECT_GT(fast.crossover, 3.0 * mpc.crossover);  // about the pair frequency, 13 vs 2.8 rad/s
  EXPECT_LT(fast.delay_margin, mpc.delay_margin);
  EXPECT_GT(fast.delay_margin, 0.0);
  EXPECT_LT(fast.damping_ratio, 0.1);  // sum of poles fixed at -K2: the pair is lightly damped
  EXPECT_GT(fast.damping_ratio, 0.0);
}

TEST(EstimatorDesign, DelayLimitedBandwidthKeepsTheMargin) {
  const AxisLoop l = axisLoop(kK1, kK2, 1.0, 1.0);
  double previous = 1e9;
  for (double delay : {0.005, 0.01, 0.02, 0.05}) {
    const double bw = delayLimitedBandwidth(l, delay);
    EXPECT_NEAR(loopMargins(l, gainForBandwidth(l, bw)).delay_margin, delay, 1e-6 * delay) << delay;
    EXPECT_LT(bw, previous);  // a longer delay to tolerate, a slower estimate
    previous = bw;
  }
}

}  // namespace
