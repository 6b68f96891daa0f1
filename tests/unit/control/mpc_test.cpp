// MPC law (eqs. 18-31) against an independent evaluation of the cost of eq. 24.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <uvms/control/mpc.hpp>

namespace {

using uvms::control::NominalModel;
using uvms::control::Reference;
using uvms::mpc::MpcLaw;
using uvms::plant::Mat4;
using uvms::plant::State;
using uvms::plant::Vec4;

// Eq. 24 evaluated directly: 1/2 int_0^td |e_q(t + th)|^2 dth with the Taylor prediction of
// eq. 19, qdd from the nominal forward dynamics (plant::Model, not the law's code), composite
// Simpson with n intervals. The integrand is a degree-4 polynomial in th, so Simpson's error
// is td h^4 max|f''''| / 180 with h = td / n.
double quadratureCost(const uvms::plant::Model& model, double link_mass, const State& x,
                      const Reference& r, const Vec4& tau, double td, int n) {
  uvms::plant::Workspace ws;
  Vec4 qdd;
  model.forwardDynamics(x.q, x.qd, link_mass, tau, qdd, ws);
  auto integrand = [&](double th) {
    const Vec4 q_pred = x.q + th * x.qd + 0.5 * th * th * qdd;
    const Vec4 qd_pred = r.q + th * r.qd + 0.5 * th * th * r.qdd;
    return 0.5 * (q_pred - qd_pred).squaredNorm();
  };
  const double h = td / n;
  double sum = integrand(0.0) + integrand(td);
  for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * integrand(i * h);
  return sum * h / 3.0;
}

// Newton on the quadrature cost with a central finite-difference gradient and Hessian.
// The cost is quadratic in tau (Simpson is linear in the integrand), so the differences have
// no truncation error and the step size only trades round-off.
Vec4 minimiseNumerically(const uvms::plant::Model& model, double link_mass, const State& x,
                         const Reference& r, double td, int n) {
  auto f = [&](const Vec4& tau) { return quadratureCost(model, link_mass, x, r, tau, td, n); };
  Vec4 tau = Vec4::Zero();
  const double h = 10.0;  // [N]; Hessian entries ~ td^5/20 / M^2 ~ 1e-6..1e-3
  for (int iter = 0; iter < 4; ++iter) {
    Vec4 g;
    Mat4 H;
    for (int i = 0; i < 4; ++i) {
      const Vec4 ei = Vec4::Unit(i) * h;
      g(i) = (f(tau + ei) - f(tau - ei)) / (2.0 * h);
      for (int j = 0; j < 4; ++j) {
        const Vec4 ej = Vec4::Unit(j) * h;
        H(i, j) = (f(tau + ei + ej) - f(tau + ei - ej) - f(tau - ei + ej) + f(tau - ei - ej)) /
                  (4.0 * h * h);
      }
    }
    tau -= H.ldlt().solve(g);
  }
  return tau;
}

struct Sample {
  State x;
  Reference r;
};

Sample randomSample(std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(-1.0, 1.0), ang(-3.0, 3.0), vel(-1.0, 1.0),
      acc(-2.0, 2.0);
  Sample s;
  s.x.q << pos(rng), pos(rng), ang(rng), ang(rng);
  s.x.qd << vel(rng), vel(rng), vel(rng), vel(rng);
  s.r.q << pos(rng), pos(rng), ang(rng), ang(rng);
  s.r.qd << vel(rng), vel(rng), vel(rng), vel(rng);
  s.r.qdd << acc(rng), acc(rng), acc(rng), acc(rng);
  return s;
}

TEST(MpcLaw, ClosedFormIsTheNumericMinimiserOfEq24AndCostMatchesQuadrature) {
  const NominalModel nominal;  // drag and gravity modelled, so forwardDynamics is the belief
  std::mt19937 rng(20240611u);
  std::uniform_real_distribution<double> td_dist(0.3, 2.0);
  const int n_simpson = 400;
  double worst_tau = 0.0, worst_cost = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double td = td_dist(rng);
    const MpcLaw law(nominal, td);
    const Sample s = randomSample(rng);
    uvms::mpc::Workspace ws;
    Vec4 tau;
    law.compute(s.x, s.r, tau, ws);

    const Vec4 tau_num =
        minimiseNumerically(law.model(), nominal.params.link_mass, s.x, s.r, td, n_simpson);
    const double rel_tau = (tau_num - tau).norm() / std::max(1.0, tau.norm());
    worst_tau = std::max(worst_tau, rel_tau);
    EXPECT_LT(rel_tau, 1e-6) << "sample " << k << " td " << td;

    // cost() against the quadrature at the optimum and at a random other command.
    std::normal_distribution<double> dtau(0.0, 100.0);
    const Vec4 tau_other = tau + Vec4(dtau(rng), dtau(rng), dtau(rng), dtau(rng));
    for (const Vec4& t : {tau, tau_other}) {
      const double c_law = law.cost(s.x, s.r, t, ws);
      const double c_quad =
          quadratureCost(law.model(), nominal.params.link_mass, s.x, s.r, t, td, n_simpson);
      const double rel = std::abs(c_law - c_quad) / std::max(1e-12, std::abs(c_quad));
      worst_cost = std::max(worst_cost, rel);
      EXPECT_LT(rel, 1e-9) << "sample " << k;
    }
    // The closed form is a minimum: any other command costs more.
    EXPECT_LT(law.cost(s.x, s.r, tau, ws), law.cost(s.x, s.r, tau_other, ws));
  }
  std::printf("worst relative |tau_num - tau| = %.3e, worst cost mismatch = %.3e\n",
              worst_tau, worst_cost);
}

TEST(MpcLaw, GainsAreTheRatiosOfTheRBlocks) {
  const NominalModel nominal;
  for (const double td : {1.0, 2.0}) {
    const MpcLaw law(nominal, td);
    EXPECT_EQ(law.predictionTime(), td);
    EXPECT_NEAR(law.k1(), 10.0 / (3.0 * td * td), 1e-15);  // eq. 30
    EXPECT_NEAR(law.k2(), 5.0 / (2.0 * td), 1e-15);        // eq. 31
    // Independently: R_13/R_33 and R_23/R_33 with R = int_0^td T^T T (Simpson, exact here
    // for the polynomial degrees <= 4).
    const int n = 2;
    const double h = td / n;
    auto simpson = [&](auto f) { return h / 3.0 * (f(0.0) + 4.0 * f(h) + f(td)); };
    const double r13 = simpson([](double t) { return 0.5 * t * t; });
    const double r23 = simpson([](double t) { return 0.5 * t * t * t; });
    const double r33 = simpson([](double t) { return 0.25 * t * t * t * t; });
    // Simpson is exact up to cubics; the quartic's error is td^5/2880 * 6 (f'''' = 6).
    const double r33_exact = r33 - td * h * h * h * h * 6.0 / 180.0;
    EXPECT_NEAR(law.k1(), r13 / r33_exact, 1e-12);
    EXPECT_NEAR(law.k2(), r23 / r33_exact, 1e-12);
  }
  EXPECT_NEAR(MpcLaw(nominal, 1.0).k1() / MpcLaw(nominal, 2.0).k1(), 4.0, 1e-12);
}

TEST(MpcLaw, InvalidPredictionTimeThrows) {
  const NominalModel nominal;
  for (const double td : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(MpcLaw(nominal, td), std::invalid_argument) << td;
  }
}

TEST(MpcLaw, UnmodelledTermsAreLeftOut) {
  NominalModel full;
  NominalModel bare = full;
  bare.drag = false;
  bare.gravity = false;
  const MpcLaw law_full(full, 1.0), law_bare(bare, 1.0);
  std::mt19937 rng(7u);
  const Sample s = randomSample(rng);
  uvms::mpc::Workspace ws_full, ws_bare;
  Vec4 tau_full, tau_bare;
  law_full.compute(s.x, s.r, tau_full, ws_full);
  law_bare.compute(s.x, s.r, tau_bare, ws_bare);
  const uvms::plant::Model model(full.params);
  const Vec4 expected_gap =
      model.gravityVector(s.x.q, full.params.link_mass) + model.dragVector(s.x.qd);
  EXPECT_LT((tau_full - tau_bare - expected_gap).norm(), 1e-9 * expected_gap.norm());
  EXPECT_GT(expected_gap.norm(), 1.0);
  EXPECT_TRUE(ws_bare.model.gravity.isZero(0.0));
  EXPECT_TRUE(ws_bare.model.drag.isZero(0.0));
}

}  // namespace
