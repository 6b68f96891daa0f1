// Model-level checks: M, C, h, D against their definitions (docs/model.md, "Tests").
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "test_support.hpp"
#include "uvms/plant/model.hpp"

namespace uvms::plant {
namespace {

using test::derivative5;
using test::kPi;
using test::Sampler;

constexpr int kSamples = 1000;

double maxAbs(const Mat4& A) { return A.cwiseAbs().maxCoeff(); }

TEST(PlantModel, MassMatrixSymmetricPositiveDefinite) {
  const Model model;
  Sampler rng(1);
  double min_eig = 1e300;
  for (int n = 0; n < kSamples; ++n) {
    const Vec4 q = rng.configuration();
    // Half the samples at the nominal m0, half over the m0 +- A range.
    const double m = (n % 2 == 0) ? model.params().link_mass : rng.linkMass();
    Mat4 M;
    model.massMatrix(q, m, M);
    ASSERT_LE(maxAbs(M - M.transpose()), 1e-12 * maxAbs(M)) << "q=" << q.transpose();
    Eigen::LLT<Mat4> llt(M);
    ASSERT_EQ(llt.info(), Eigen::Success) << "q=" << q.transpose() << " m=" << m;
    const double e = Eigen::SelfAdjointEigenSolver<Mat4>(M, Eigen::EigenvaluesOnly).eigenvalues()[0];
    ASSERT_GT(e, 0.0);
    min_eig = std::min(min_eig, e);
  }
  std::cout << "smallest eigenvalue of M over " << kSamples << " states: " << min_eig << "\n";
}

// M must be the Hessian of the kinetic energy in qd. kineticEnergy integrates point
// velocities along the rod and never uses M, so this checks the Jacobian algebra.
// T is exactly quadratic in qd, so polarisation with unit steps is exact up to rounding.
TEST(PlantModel, MassMatrixIsHessianOfIndependentKineticEnergy) {
  const Model model;
  Sampler rng(2);
  for (int n = 0; n < kSamples; ++n) {
    const Vec4 q = rng.configuration();
    const double m = rng.linkMass();
    Mat4 M;
    model.massMatrix(q, m, M);
    for (int i = 0; i < kDof; ++i) {
      for (int j = 0; j < kDof; ++j) {
        const Vec4 ei = Vec4::Unit(i), ej = Vec4::Unit(j);
        const double hij = model.kineticEnergy(q, ei + ej, m) - model.kineticEnergy(q, ei - ej, m);
        // T(ei+ej) - T(ei-ej) = 2 M_ij.
        ASSERT_NEAR(M(i, j), 0.5 * hij, 1e-12 * maxAbs(M)) << "i=" << i << " j=" << j;
      }
    }
  }
}

TEST(PlantModel, MassMatrixDerivativesMatchFiniteDifferences) {
  const Model model;
  Sampler rng(3);
  constexpr double kStep = 1e-3;
  double worst = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const Vec4 q = rng.configuration();
    const double m = rng.linkMass();
    Mat4 M, dp, dl;
    model.massMatrixAndDerivatives(q, m, M, dp, dl);
    Mat4 M2;
    model.massMatrix(q, m, M2);
    ASSERT_LE(maxAbs(M - M2), 1e-13 * maxAbs(M));
    for (int k : {int{kPitch}, int{kLink}}) {
      const Mat4 fd = derivative5(
          [&](double e) {
            Mat4 Me;
            model.massMatrix(q + e * Vec4::Unit(k), m, Me);
            return Me;
          },
          kStep);
      const Mat4& an = (k == kPitch) ? dp : dl;
      worst = std::max(worst, maxAbs(an - fd) / maxAbs(M));
      ASSERT_LE(maxAbs(an - fd), 1e-9 * maxAbs(M)) << "k=" << k;
    }
    // M does not depend on X, Z.
    for (int k : {int{kX}, int{kZ}}) {
      Mat4 Me;
      model.massMatrix(q + 0.7 * Vec4::Unit(k), m, Me);
      ASSERT_EQ(Me, M);
    }
  }
  std::cout << "worst |dM_analytic - dM_fd| / |M|: " << worst << "\n";
}

// Mdot - 2C skew-symmetric, Mdot by 5-point finite differences of M along qd.
// Tolerance: |(N + N^T)_ij| <= 1e-8 |M|_max (FD truncation ~1e-13, rounding ~1e-12).
TEST(PlantModel, MdotMinusTwoCIsSkewSymmetric) {
  const Model model;
  Sampler rng(4);
  double worst = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const Vec4 q = rng.configuration();
    const Vec4 qd = rng.vector(2.0);
    const double m = rng.linkMass();
    const Mat4 Mdot = derivative5(
        [&](double e) {
          Mat4 Me;
          model.massMatrix(q + e * qd, m, Me);
          return Me;
        },
        1e-3);
    Mat4 C, M;
    model.coriolisMatrix(q, qd, m, C);
    model.massMatrix(q, m, M);
    const Mat4 N = Mdot - 2.0 * C;
    const double err = maxAbs(N + N.transpose());
    worst = std::max(worst, err / maxAbs(M));
    ASSERT_LE(err, 1e-8 * maxAbs(M)) << "q=" << q.transpose() << " qd=" << qd.transpose();
    // The check is not vacuous: Mdot and C are generally nonzero.
    if (n == 0) {
      EXPECT_GT(maxAbs(Mdot), 1e-3);
      EXPECT_GT(maxAbs(C), 1e-3);
    }
  }
  std::cout << "worst |N + N^T| / |M| with N = Mdot - 2C: " << worst << "\n";
}

TEST(PlantModel, CoriolisMatrixTimesVelocityMatchesEvaluate) {
  const Model model;
  Sampler rng(5);
  Workspace ws;
  for (int n = 0; n < kSamples; ++n) {
    const Vec4 q = rng.configuration();
    const Vec4 qd = rng.vector(2.0);
    const double m = rng.linkMass();
    Mat4 C;
    model.coriolisMatrix(q, qd, m, C);
    model.evaluate(q, qd, m, ws);
    const Vec4 Cqd = C * qd;
    ASSERT_LE((Cqd - ws.coriolis).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + Cqd.cwiseAbs().maxCoeff()));
  }
}

// M qdd + C qd + h equals d/dt(dT/dqd) - dT/dq + dU/dq evaluated numerically from
// kineticEnergy and potentialEnergy alone, along q(s) = q + s qd + s^2/2 qdd.
TEST(PlantModel, EquationsOfMotionMatchNumericEulerLagrange) {
  const Model model;
  Sampler rng(6);
  Workspace ws;
  constexpr double kStep = 1e-3;
  double worst = 0.0;
  for (int n = 0; n < kSamples; ++n) {
    const Vec4 q = rng.configuration();
    const Vec4 qd = rng.vector(2.0);
    const Vec4 qdd = rng.vector(2.0);
    const double m = rng.linkMass();

    // dT/dqd_i: central difference with a unit step is exact since T is quadratic in qd.
    auto momentum = [&](const Vec4& qq, const Vec4& vv, int i) {
      return 0.5 * (model.kineticEnergy(qq, vv + Vec4::Unit(i), m) -
                    model.kineticEnergy(qq, vv - Vec4::Unit(i), m));
    };
    Vec4 lagrange;
    for (int i = 0; i < kDof; ++i) {
      const double dp_dt = derivative5(
          [&](double s) {
            const Vec4 qs = q + s * qd + 0.5 * s * s * qdd;
            const Vec4 vs = qd + s * qdd;
            return momentum(qs, vs, i);
          },
          kStep);
      const double dT_dq = derivative5(
          [&](double e) { return model.kineticEnergy(q + e * Vec4::Unit(i), qd, m); }, kStep);
      const double dU_dq = derivative5(
          [&](double e) { return model.potentialEnergy(q + e * Vec4::Unit(i), m); }, kStep);
      lagrange[i] = dp_dt - dT_dq + dU_dq;
    }

    model.evaluate(q, qd, m, ws);
    const Vec4 mine = ws.M * qdd + ws.coriolis + ws.gravity;
    const double scale = 1.0 + (ws.M * qdd).cwiseAbs().maxCoeff() +
                         ws.coriolis.cwiseAbs().maxCoeff() + ws.gravity.cwiseAbs().maxCoeff();
    const double err = (mine - lagrange).cwiseAbs().maxCoeff() / scale;
    worst = std::max(worst, err);
    ASSERT_LE(err, 1e-8) << "q=" << q.transpose() << " qd=" << qd.transpose()
                         << "\nmodel    " << mine.transpose() << "\nlagrange " << lagrange.transpose();
  }
  std::cout << "worst relative Euler-Lagrange mismatch: " << worst << "\n";
}

TEST(PlantModel, GravityMatchesHandValuesAtZeroAngles) {
  Params p;
  p.vehicle_displaced_mass = 90.0;  // make the hull term nonzero too
  const Model model(p);
  const double m = 23.0;
  Vec4 q;
  q << 1.5, -2.0, 0.0, 0.0;
  const Vec4 h = model.gravityVector(q, m);
  const double wl = (m - p.link_displaced_mass) * p.gravity;
  EXPECT_DOUBLE_EQ(h[kX], 0.0);
  EXPECT_NEAR(h[kZ], (p.vehicle_mass - 90.0) * p.gravity + wl, 1e-12);
  EXPECT_NEAR(h[kPitch], wl * (p.vehicle_radius + 0.5 * p.link_length), 1e-12);
  EXPECT_NEAR(h[kLink], wl * 0.5 * p.link_length, 1e-12);
  // Link pointing straight up: no gravity torque.
  q[kLink] = kPi / 2.0;
  const Vec4 h_up = model.gravityVector(q, m);
  EXPECT_NEAR(h_up[kLink], 0.0, 1e-12);
  EXPECT_NEAR(h_up[kPitch], wl * p.vehicle_radius, 1e-12);
}

TEST(PlantModel, GravityIsGradientOfPotentialEnergy) {
  const Model model;
  Sampler rng(7);
  for (int n = 0; n < kSamples; ++n) {
    const Vec4 q = rng.configuration();
    const double m = rng.linkMass();
    const Vec4 h = model.gravityVector(q, m);
    for (int i = 0; i < kDof; ++i) {
      const double fd = derivative5(
          [&](double e) { return model.potentialEnergy(q + e * Vec4::Unit(i), m); }, 1e-3);
      ASSERT_NEAR(h[i], fd, 1e-8 * (1.0 + h.cwiseAbs().maxCoeff()));
    }
  }
  EXPECT_DOUBLE_EQ(model.potentialEnergy(Vec4::Zero(), 20.0), 0.0);
}

TEST(PlantModel, DragIsQuadraticAndOpposesMotion) {
  const Model model;
  const Vec4& F = model.params().drag;
  Vec4 qd;
  qd << 0.5, -2.0, 3.0, -0.1;
  const Vec4 D = model.dragVector(qd);
  for (int i = 0; i < kDof; ++i) {
    EXPECT_NEAR(D[i], F[i] * qd[i] * std::abs(qd[i]), 1e-14);
    EXPECT_GT(D[i] * qd[i], 0.0);  // positive dissipation
  }
  EXPECT_EQ(model.dragVector(Vec4::Zero()), Vec4::Zero());
}

TEST(PlantModel, LinkMassFollowsPaperLaw) {
  const Model model;
  const Params& p = model.params();
  for (double t : {0.0, 1.0, 3.7, 2.0 * kPi / p.link_mass_frequency, 100.0}) {
    EXPECT_NEAR(model.linkMass(t),
                p.link_mass + p.link_mass_amplitude * std::cos(p.link_mass_frequency * t), 1e-12);
  }
  EXPECT_NEAR(model.linkMass(0.0), 30.0, 1e-12);
  EXPECT_NEAR(model.linkMass(kPi / 0.5), 10.0, 1e-12);
}

TEST(PlantModel, ForwardDynamicsAtRestIsMinusMinvH) {
  const Model model;
  Sampler rng(8);
  Workspace ws;
  for (int n = 0; n < 100; ++n) {
    const Vec4 q = rng.configuration();
    const double m = rng.linkMass();
    Vec4 qdd;
    model.forwardDynamics(q, Vec4::Zero(), m, Vec4::Zero(), qdd, ws);
    Mat4 M;
    model.massMatrix(q, m, M);
    const Vec4 expected = -M.inverse() * model.gravityVector(q, m);
    ASSERT_LE((qdd - expected).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + expected.cwiseAbs().maxCoeff()));
  }
}

}  // namespace
}  // namespace uvms::plant
