// The per-axis compensator: scaling of the inputs and the three ways rho becomes a force.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <uvms/control/fuzzy.hpp>

namespace uvms::fuzzy {
namespace {

struct Sample {
  Vec4 e, edot, delta;
};

Sample randomSample(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Sample s;
  for (int i = 0; i < 4; ++i) {
    s.e(i) = 0.4 * n(rng);
    s.edot(i) = 0.8 * n(rng);
    s.delta(i) = 20.0 * n(rng);
  }
  return s;
}

CompensatorConfig configWith(ScaleMode mode) {
  CompensatorConfig c;
  c.e_range << 0.5, 0.25, 0.3, 0.2;
  c.edot_range << 1.0, 0.5, 0.6, 0.4;
  c.gain << 10.0, 20.0, 3.0, 4.0;
  c.scale_mode = mode;
  return c;
}

TEST(FuzzyCompensator, ScaleModesFollowTheirFormulas) {
  std::mt19937_64 rng(314u);
  for (const ScaleMode mode : {ScaleMode::kEstimateMagnitude, ScaleMode::kEstimate,
                               ScaleMode::kFixed}) {
    const CompensatorConfig cfg = configWith(mode);
    const FuzzyCompensator comp(cfg);
    const MamdaniEngine engine(cfg.engine);
    for (int n = 0; n < 200; ++n) {
      const Sample s = randomSample(rng);
      Vec4 rho;
      Vec4 u;
      comp.compute(s.e, s.edot, s.delta, rho, u);
      for (int i = 0; i < 4; ++i) {
        const double expect_rho =
            engine.evaluate(s.e(i) / cfg.e_range(i), s.edot(i) / cfg.edot_range(i));
        EXPECT_EQ(rho(i), expect_rho);
        double expect_u = 0.0;
        switch (mode) {
          case ScaleMode::kEstimateMagnitude: expect_u = expect_rho * std::abs(s.delta(i)); break;
          case ScaleMode::kEstimate: expect_u = expect_rho * s.delta(i); break;
          case ScaleMode::kFixed: expect_u = expect_rho * cfg.gain(i); break;
        }
        EXPECT_EQ(u(i), expect_u);
      }
    }
  }
}

// With the magnitude mode the force has rho's sign whatever the estimate's sign; with the
// literal eq. 44 a negative estimate flips it.
TEST(FuzzyCompensator, SignOfTheForce) {
  const Vec4 e = Vec4::Constant(0.2);      // scaled 0.4 .. 1.0: positive error
  const Vec4 edot = Vec4::Constant(0.15);  // positive rate, inside each edot range
  const Vec4 delta = (Vec4() << -5.0, 5.0, -1.0, 1.0).finished();
  CompensatorConfig cfg = configWith(ScaleMode::kEstimateMagnitude);
  cfg.e_range = Vec4::Constant(0.5);
  cfg.edot_range = Vec4::Constant(0.5);
  Vec4 rho;
  Vec4 u;
  FuzzyCompensator(cfg).compute(e, edot, delta, rho, u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(rho(i), 0.0);
    EXPECT_GT(u(i), 0.0);
  }
  cfg.scale_mode = ScaleMode::kEstimate;
  FuzzyCompensator(cfg).compute(e, edot, delta, rho, u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(u(i) > 0.0, delta(i) > 0.0);
  // Negative error and rate: negative rho.
  FuzzyCompensator(cfg).compute(-e, -edot, delta, rho, u);
  for (int i = 0; i < 4; ++i) EXPECT_LT(rho(i), 0.0);
}

TEST(FuzzyCompensator, InputScalingPerAxis) {
  // Same physical error on every axis, different ranges: each axis sees e_i / e_range_i.
  CompensatorConfig cfg = configWith(ScaleMode::kFixed);
  cfg.e_range << 0.1, 0.2, 0.4, 0.8;
  cfg.edot_range = Vec4::Constant(1.0);
  const FuzzyCompensator comp(cfg);
  const MamdaniEngine engine(cfg.engine);
  Vec4 rho;
  Vec4 u;
  comp.compute(Vec4::Constant(0.08), Vec4::Zero(), Vec4::Zero(), rho, u);
  EXPECT_NEAR(rho(0), engine.evaluate(0.8, 0.0), 1e-15);
  EXPECT_NEAR(rho(1), engine.evaluate(0.4, 0.0), 1e-15);
  EXPECT_NEAR(rho(2), engine.evaluate(0.2, 0.0), 1e-15);
  EXPECT_NEAR(rho(3), engine.evaluate(0.1, 0.0), 1e-15);
  EXPECT_NE(rho(0), rho(3));
}

TEST(FuzzyCompensator, InvalidRangesThrow) {
  for (const double bad : {0.0, -1.0, static_cast<double>(NAN), static_cast<double>(INFINITY)}) {
    CompensatorConfig c;
    c.e_range(2) = bad;
    EXPECT_THROW(FuzzyCompensator{c}, std::invalid_argument) << bad;
    CompensatorConfig d;
    d.edot_range(1) = bad;
    EXPECT_THROW(FuzzyCompensator{d}, std::invalid_argument) << bad;
  }
  CompensatorConfig g;
  g.gain(0) = NAN;
  EXPECT_THROW(FuzzyCompensator{g}, std::invalid_argument);
  CompensatorConfig r;
  r.engine.rules[0][0] = 12;
  EXPECT_THROW(FuzzyCompensator{r}, std::invalid_argument);
}

}  // namespace
}  // namespace uvms::fuzzy
