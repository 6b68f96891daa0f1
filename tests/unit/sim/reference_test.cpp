#include <gtest/gtest.h>

#include <cmath>

#include <uvms/sim/reference.hpp>

namespace uvms::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Central differences of q and qd must match the analytic qd and qdd of every kind.
TEST(Reference, DerivativesMatchFiniteDifferences) {
  const AxisReference kinds[] = {
      {ReferenceKind::kConstant, 0.0, 0.0, 0.0, 0.7, 1.0},
      {ReferenceKind::kSine, 1.3, 0.9, 0.4, -0.2, 1.0},
      {ReferenceKind::kCosine, 0.8, 2.1, -1.0, 0.5, 1.0},
      {ReferenceKind::kExpRise, kPi, 0.0, 0.0, 0.1, 2.0},
  };
  const double h = 1e-5;
  for (const auto& a : kinds) {
    for (double t : {0.0, 0.37, 2.5, 7.9, 19.0}) {
      double q, qd, qdd, qp, qdp, qddp, qm, qdm, qddm;
      a.evaluate(t, q, qd, qdd);
      a.evaluate(t + h, qp, qdp, qddp);
      a.evaluate(t - h, qm, qdm, qddm);
      EXPECT_NEAR((qp - qm) / (2 * h), qd, 1e-7) << referenceKindName(a.kind) << " t=" << t;
      EXPECT_NEAR((qdp - qdm) / (2 * h), qdd, 1e-7) << referenceKindName(a.kind) << " t=" << t;
    }
  }
}

TEST(Reference, PaperTrajectoryValues) {
  const ReferenceSpec s = ReferenceSpec::paper();
  control::Reference r;
  s.evaluate(0.0, r);
  EXPECT_DOUBLE_EQ(r.q[plant::kX], 0.0);
  EXPECT_DOUBLE_EQ(r.q[plant::kZ], 1.0);
  EXPECT_DOUBLE_EQ(r.q[plant::kPitch], 0.0);
  EXPECT_DOUBLE_EQ(r.qd[plant::kLink], kPi / 2.0);
  s.evaluate(2.5, r);
  EXPECT_NEAR(r.q[plant::kX], std::sin(kPi / 2.0), 1e-15);
  EXPECT_NEAR(r.q[plant::kZ], std::cos(kPi / 2.0), 1e-15);
  EXPECT_NEAR(r.q[plant::kLink], kPi * (1.0 - std::exp(-1.25)), 1e-15);
}

TEST(Reference, KindNamesRoundTripAndValidation) {
  for (ReferenceKind k : {ReferenceKind::kConstant, ReferenceKind::kSine, ReferenceKind::kCosine,
                          ReferenceKind::kExpRise}) {
    ReferenceKind parsed = ReferenceKind::kConstant;
    ASSERT_TRUE(parseReferenceKind(referenceKindName(k), parsed));
    EXPECT_EQ(parsed, k);
  }
  ReferenceKind unused;
  EXPECT_FALSE(parseReferenceKind("triangle", unused));
  AxisReference a{ReferenceKind::kExpRise, 1.0, 0.0, 0.0, 0.0, 0.0};
  EXPECT_NE(validate(a).find("time_constant"), std::string::npos);
  a.time_constant = 1.0;
  EXPECT_TRUE(validate(a).empty());
}

}  // namespace
}  // namespace uvms::sim
