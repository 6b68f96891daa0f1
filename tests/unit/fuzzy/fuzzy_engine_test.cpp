// Properties of the Mamdani engine: terms, Table 2, symmetry, range, validation.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <uvms/control/fuzzy.hpp>

#include "fuzzy_test_support.hpp"

namespace uvms::fuzzy {
namespace {

// Centre of gravity of triangle t clipped to [lo, hi] at full height, by the textbook
// formulas (area-weighted centroids of the two right triangles, cut where needed).
double clippedTriangleCentroid(const Triangle& t, double lo, double hi) {
  // Integrate the two linear sides analytically over their parts inside [lo, hi].
  double area = 0.0;
  double moment = 0.0;
  auto side = [&](double x0, double x1, double m0, double m1) {
    const double s0 = std::max(x0, lo);
    const double s1 = std::min(x1, hi);
    if (!(s1 > s0)) return;
    const double slope = (m1 - m0) / (x1 - x0);
    const double v0 = m0 + slope * (s0 - x0);
    const double v1 = m0 + slope * (s1 - x0);
    area += 0.5 * (s1 - s0) * (v0 + v1);
    moment += (s1 - s0) / 6.0 * (s0 * (2 * v0 + v1) + s1 * (v0 + 2 * v1));
  };
  side(t.a, t.b, 0.0, 1.0);
  side(t.b, t.c, 1.0, 0.0);
  return moment / area;
}

TEST(FuzzyTriangle, MembershipIncludingVerticalEdges) {
  const Triangle t{-1.0, 0.5, 1.0};
  EXPECT_EQ(t(-1.0), 0.0);
  EXPECT_EQ(t(0.5), 1.0);
  EXPECT_DOUBLE_EQ(t(-0.25), 0.5);
  EXPECT_DOUBLE_EQ(t(0.75), 0.5);
  EXPECT_EQ(t(1.5), 0.0);
  EXPECT_EQ(t(-1.5), 0.0);
  const Triangle left{0.0, 0.0, 2.0};  // a == b
  EXPECT_EQ(left(0.0), 1.0);
  EXPECT_EQ(left(-1e-12), 0.0);
  EXPECT_DOUBLE_EQ(left(0.5), 0.75);
  const Triangle right{0.0, 2.0, 2.0};  // b == c
  EXPECT_EQ(right(2.0), 1.0);
  EXPECT_EQ(right(2.0 + 1e-12), 0.0);
  EXPECT_DOUBLE_EQ(right(1.5), 0.75);
}

TEST(FuzzyTerms, UniformTermsCrossAtHalfAndSumToOne) {
  const TermSet t = EngineConfig::uniformTerms();
  for (int k = 0; k < kTerms; ++k) {
    EXPECT_NEAR(t[k].b, (k - 3) / 3.0, 1e-15);
    EXPECT_NEAR(t[k].b - t[k].a, 1.0 / 3.0, 1e-15);
    EXPECT_NEAR(t[k].c - t[k].b, 1.0 / 3.0, 1e-15);
  }
  EXPECT_NEAR(t[kNB].a, -4.0 / 3.0, 1e-15);
  EXPECT_NEAR(t[kPB].c, 4.0 / 3.0, 1e-15);
  for (int k = 0; k + 1 < kTerms; ++k) {
    const double mid = 0.5 * (t[k].b + t[k + 1].b);
    EXPECT_NEAR(t[k](mid), 0.5, 1e-12);
    EXPECT_NEAR(t[k + 1](mid), 0.5, 1e-12);
  }
  // A partition of unity on [-1, 1]: exactly the neighbours share each point.
  for (int i = 0; i <= 600; ++i) {
    const double x = -1.0 + i / 300.0;
    double sum = 0.0;
    for (const Triangle& tr : t) sum += tr(x);
    EXPECT_NEAR(sum, 1.0, 1e-12) << x;
  }
}

TEST(FuzzyRules, PaperTableAsPrinted) {
  const RuleTable r = EngineConfig::paperRules();
  // Spot checks straight from the printed table (row edot, column e).
  EXPECT_EQ(r[kNB][kNB], kNB);
  EXPECT_EQ(r[kNB][kPB], kPS);
  EXPECT_EQ(r[kZE][kZE], kZE);
  EXPECT_EQ(r[kZE][kNB], kNM);
  EXPECT_EQ(r[kPM][kPB], kNB);  // the odd entry, kept as printed
  EXPECT_EQ(r[kPB][kPB], kZE);
  EXPECT_EQ(r[kPB][kNB], kZE);
  // The inner 5x5 block is point-antisymmetric: rule(-edot, -e) = -rule(edot, e).
  for (int i = kNM; i <= kPM; ++i) {
    for (int j = kNM; j <= kPM; ++j) EXPECT_EQ(r[6 - i][6 - j], 6 - r[i][j]) << i << "," << j;
  }
}

TEST(FuzzyEngine, ZeroInputGivesZero) {
  const MamdaniEngine engine(EngineConfig::paperDefault());
  EXPECT_EQ(engine.evaluate(0.0, 0.0), 0.0);
}

// At a pair of peaks exactly one rule fires at strength 1, so rho is the centroid of that
// rule's output term (clipped to the output range). Checks rows = edot, columns = e.
TEST(FuzzyEngine, AtPeaksRhoIsTheFiredTermsCentroid) {
  const EngineConfig c = EngineConfig::paperDefault();
  const MamdaniEngine engine(c);
  for (int i = 0; i < kTerms; ++i) {
    for (int j = 0; j < kTerms; ++j) {
      const double e = c.e_terms[j].b;
      const double edot = c.edot_terms[i].b;
      const Triangle& out = c.output_terms[c.rules[i][j]];
      EXPECT_NEAR(engine.evaluate(e, edot), clippedTriangleCentroid(out, -1.0, 1.0), 1e-14)
          << "edot " << kTermNames[i] << ", e " << kTermNames[j];
    }
  }
  // The two corners that tell rows from columns: (e PB, edot NB) -> PS, (e NB, edot PB) -> ZE.
  EXPECT_NEAR(engine.evaluate(1.0, -1.0), 1.0 / 3.0, 1e-14);
  EXPECT_NEAR(engine.evaluate(-1.0, 1.0), 0.0, 1e-14);
}

TEST(FuzzyEngine, InputsOutsideTheUniverseAreClamped) {
  const MamdaniEngine engine(EngineConfig::paperDefault());
  EXPECT_EQ(engine.evaluate(5.0, -0.3), engine.evaluate(1.0, -0.3));
  EXPECT_EQ(engine.evaluate(-0.2, -7.0), engine.evaluate(-0.2, -1.0));
  EXPECT_EQ(engine.evaluate(INFINITY, -INFINITY), engine.evaluate(1.0, -1.0));
  EXPECT_TRUE(std::isnan(engine.evaluate(NAN, 0.0)));
  EXPECT_TRUE(std::isnan(engine.evaluate(0.0, NAN)));
}

TEST(FuzzyEngine, OutputStaysInRange) {
  for (const EngineConfig& c : {EngineConfig::paperDefault(), test::irregularConfig(false),
                                test::irregularConfig(true)}) {
    const MamdaniEngine engine(c);
    for (const auto& [e, edot] : test::samplePairs(3000, 3u)) {
      const double rho = engine.evaluate(e, edot);
      EXPECT_GE(rho, c.output_min);
      EXPECT_LE(rho, c.output_max);
    }
  }
}

// Inner region (|e|, |edot| <= 2/3) of the paper engine: rules there are antisymmetric and the
// terms symmetric, so rho(-e, -edot) = -rho(e, edot); and e, edot > 0 gives rho > 0.
TEST(FuzzyEngine, InnerRegionIsAntisymmetricAndSignCorrect) {
  const MamdaniEngine engine(EngineConfig::paperDefault());
  std::mt19937_64 rng(11u);
  std::uniform_real_distribution<double> in(-2.0 / 3.0, 2.0 / 3.0);
  for (int n = 0; n < 2000; ++n) {
    const double e = in(rng);
    const double edot = in(rng);
    const double rho = engine.evaluate(e, edot);
    EXPECT_NEAR(engine.evaluate(-e, -edot), -rho, 1e-12);
    if (e > 0.0 && edot > 0.0) {
      EXPECT_GT(rho, 0.0) << e << "," << edot;
    }
    if (e < 0.0 && edot < 0.0) {
      EXPECT_LT(rho, 0.0) << e << "," << edot;
    }
  }
  // Outside it Table 2 is not antisymmetric: (PB, PB) -> ZE but (NB, NB) -> NB.
  EXPECT_NEAR(engine.evaluate(1.0, 1.0), 0.0, 1e-14);
  EXPECT_LT(engine.evaluate(-1.0, -1.0), -0.8);
}

TEST(FuzzyEngine, NothingFiresGivesZero) {
  EngineConfig c = EngineConfig::paperDefault();
  // Move every e term outside the universe: no rule can fire.
  for (Triangle& t : c.e_terms) t = Triangle{2.0, 2.5, 3.0};
  const MamdaniEngine engine(c);
  EXPECT_EQ(engine.evaluate(0.3, 0.1), 0.0);
  Strengths none{};
  EXPECT_EQ(engine.centroid(none), 0.0);
  // Strength on a term lying wholly outside the output range: no area, so 0 as well.
  EngineConfig d = EngineConfig::paperDefault();
  d.output_terms[kPB] = Triangle{1.5, 2.0, 2.5};
  Strengths only_pb{};
  only_pb[kPB] = 1.0;
  EXPECT_EQ(MamdaniEngine(d).centroid(only_pb), 0.0);
}

void expectInvalid(const EngineConfig& c, const std::string& fragment) {
  try {
    MamdaniEngine engine(c);
    ADD_FAILURE() << "accepted a config that should throw (" << fragment << ")";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find(fragment), std::string::npos) << ex.what();
  }
}

TEST(FuzzyEngine, InvalidConfigsThrowWithAMessage) {
  EngineConfig c = EngineConfig::paperDefault();
  c.e_terms[kPS] = Triangle{0.5, 0.2, 0.9};
  expectInvalid(c, "e_terms[PS]");
  c = EngineConfig::paperDefault();
  c.edot_terms[kNB] = Triangle{0.1, 0.1, 0.1};  // zero width
  expectInvalid(c, "edot_terms[NB]");
  c = EngineConfig::paperDefault();
  c.output_terms[kZE] = Triangle{-0.1, NAN, 0.1};
  expectInvalid(c, "output_terms[ZE]");
  c = EngineConfig::paperDefault();
  c.output_min = 1.0;
  c.output_max = 1.0;
  expectInvalid(c, "output range");
  c = EngineConfig::paperDefault();
  c.output_max = INFINITY;
  expectInvalid(c, "output range");
  c = EngineConfig::paperDefault();
  c.rules[kPM][kNS] = 7;
  expectInvalid(c, "rules[edot PM][e NS] = 7");
  c = EngineConfig::paperDefault();
  c.rules[kNB][kZE] = -1;
  expectInvalid(c, "allowed 0..6");
  // Vertical edges are allowed.
  c = EngineConfig::paperDefault();
  c.output_terms[kPB] = Triangle{2.0 / 3.0, 1.0, 1.0};
  EXPECT_NO_THROW(MamdaniEngine{c});
}

}  // namespace
}  // namespace uvms::fuzzy
