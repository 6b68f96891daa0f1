// Our exact engine against two independent oracles: fuzzylite 6 (sampled centroid) and a
// brute-force midpoint integration of the aggregated set.
#include <fl/Headers.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <uvms/control/fuzzy.hpp>

#include "fuzzy_test_support.hpp"
#include "fuzzylite_oracle.hpp"

namespace uvms::fuzzy {
namespace {

constexpr int kFlResolution = 100000;

using oracle::buildFuzzylite;

double evalFuzzylite(fl::Engine& engine, double e, double edot) {
  engine.getInputVariable(0)->setValue(std::clamp(e, -1.0, 1.0));
  engine.getInputVariable(1)->setValue(std::clamp(edot, -1.0, 1.0));
  engine.process();
  return engine.getOutputVariable(0)->getValue();
}

// Bound on fuzzylite's own error for one input. Its Centroid is a midpoint rule with cells of
// width dx. On a cell where the aggregated set mu is linear the rule is exact for the area and
// errs by dx^3/12 * mu' for the moment (y mu is quadratic); summed, that telescopes to at most
// dx^2/12 per unit of variation of mu, so <= dx^2/6 overall. A cell holding a kink whose slope
// changes by ds errs by <= ds dx^2/8 in area and |y| times that in moment; a cell holding a
// vertical edge (jump <= 1) errs by <= dx/2 in area and |y| dx/2 in moment. With K active terms
// there are at most 4K vertices and 2 crossings per pair, ds <= 2 s_max (steepest side), and
// the centroid error is <= (dM + |z| dA) / A.
double fuzzyliteErrorBound(const EngineConfig& c, const Strengths& w, double area, int res) {
  const double dx = (c.output_max - c.output_min) / res;
  const double y_max = std::max(std::abs(c.output_min), std::abs(c.output_max));
  double s_max = 0.0;
  int active = 0;
  int jumps = 0;
  for (int k = 0; k < kTerms; ++k) {
    if (!(w[k] > 0.0)) continue;
    const Triangle& t = c.output_terms[k];
    ++active;
    if (t.b > t.a) s_max = std::max(s_max, 1.0 / (t.b - t.a));
    if (t.c > t.b) s_max = std::max(s_max, 1.0 / (t.c - t.b));
    jumps += (t.a == t.b) + (t.b == t.c);
  }
  const double kinks = 4.0 * active + active * (active - 1.0);
  const double d_area = kinks * 2.0 * s_max * dx * dx / 8.0 + jumps * dx / 2.0;
  const double d_moment = y_max * d_area + dx * dx / 6.0;
  return (d_moment + y_max * d_area) / area;
}

// fuzzylite compares with a tolerance of 1e-6 by default, so within 1e-6 of a peak it says
// membership 1; make its comparisons exact so it computes the same memberships as we do.
class FuzzyliteOracle : public ::testing::Test {
 protected:
  void SetUp() override {
    saved_ = fl::fuzzylite::macheps();
    fl::fuzzylite::setMachEps(0.0);
  }
  void TearDown() override { fl::fuzzylite::setMachEps(saved_); }

  /// Compares every sample pair with its own error bound; prints the largest error and the
  /// largest error / bound ratio.
  static void expectMatches(const char* name, const EngineConfig& c, int n_random,
                            unsigned seed) {
    const MamdaniEngine ours(c);
    auto oracle = buildFuzzylite(c, kFlResolution);
    double worst = 0.0;
    double worst_ratio = 0.0;
    for (const auto& [e, edot] : test::samplePairs(n_random, seed)) {
      const double fl_rho = evalFuzzylite(*oracle, e, edot);
      const double rho = ours.evaluate(e, edot);
      const Strengths w = test::referenceStrengths(c, e, edot);
      const double area = test::bruteCog(c, w, 20000).area;
      const double bound = fuzzyliteErrorBound(c, w, area, kFlResolution);
      EXPECT_NEAR(rho, fl_rho, bound) << "e=" << e << " edot=" << edot;
      worst = std::max(worst, std::abs(rho - fl_rho));
      worst_ratio = std::max(worst_ratio, std::abs(rho - fl_rho) / bound);
    }
    std::printf("%s: %zu inputs, max |ours - fuzzylite(res %d)| = %.3e, max error/bound = %.3f\n",
                name, test::samplePairs(n_random, seed).size(), kFlResolution, worst,
                worst_ratio);
  }

 private:
  double saved_ = 0.0;
};

TEST_F(FuzzyliteOracle, PaperEngineMatchesFuzzylite) {
  expectMatches("paper engine", EngineConfig::paperDefault(), 5000, 20240601u);
}

TEST_F(FuzzyliteOracle, IrregularTermsAndCustomRulesMatchFuzzylite) {
  expectMatches("irregular engine", test::irregularConfig(false), 500, 99u);
}

// With vertical edges fuzzylite itself is only O(dx) accurate; the brute-force oracle below,
// which cuts its cells at the edges, checks these configurations tightly.
TEST_F(FuzzyliteOracle, VerticalEdgesMatchFuzzyliteToItsResolution) {
  expectMatches("vertical-edge engine", test::irregularConfig(true), 500, 1234u);
}

// Second oracle: 1e6-cell midpoint rule, our own plain rule firing. Error O(dx^2) ~ 1e-11.
void expectMatchesBruteForce(const EngineConfig& c, int n_random, unsigned seed) {
  const MamdaniEngine ours(c);
  const double tol = 1e-9 * (c.output_max - c.output_min);
  double worst = 0.0;
  for (const auto& [e, edot] : test::samplePairs(n_random, seed)) {
    const Strengths w = test::referenceStrengths(c, e, edot);
    const Strengths w_ours = ours.strengths(e, edot);
    for (int k = 0; k < kTerms; ++k) ASSERT_EQ(w_ours[k], w[k]) << "term " << kTermNames[k];
    const double brute = test::bruteCentroid(c, w, 1000000);
    const double rho = ours.evaluate(e, edot);
    EXPECT_NEAR(rho, brute, tol) << "e=" << e << " edot=" << edot;
    worst = std::max(worst, std::abs(rho - brute));
  }
  std::printf("max |ours - brute force(1e6 cells)| = %.3e (tolerance %.3e)\n", worst, tol);
}

TEST(FuzzyBruteForce, PaperEngine) {
  expectMatchesBruteForce(EngineConfig::paperDefault(), 200, 5u);
}

TEST(FuzzyBruteForce, IrregularEngine) { expectMatchesBruteForce(test::irregularConfig(false), 100, 6u); }

TEST(FuzzyBruteForce, VerticalEdges) { expectMatchesBruteForce(test::irregularConfig(true), 100, 7u); }

// The centroid on its own, with strengths no input pair of the paper engine can produce
// (all seven terms active at once, arbitrary levels).
TEST(FuzzyBruteForce, CentroidWithArbitraryStrengths) {
  for (const bool vertical : {false, true}) {
    const EngineConfig c = test::irregularConfig(vertical);
    const MamdaniEngine ours(c);
    std::mt19937_64 rng(42u);
    std::uniform_real_distribution<double> level(0.0, 1.0);
    std::bernoulli_distribution on(0.7);
    for (int n = 0; n < 60; ++n) {
      Strengths w{};
      for (double& x : w) x = on(rng) ? level(rng) : 0.0;
      if (n % 10 == 0) w.fill(1.0);
      EXPECT_NEAR(ours.centroid(w), test::bruteCentroid(c, w, 1000000), 2.6e-9)
          << "sample " << n << " vertical=" << vertical;
    }
  }
}

}  // namespace
}  // namespace uvms::fuzzy
