// Perturbation estimator (eqs. 32-40): start-up Lyapunov solve, validation, the Euler step.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <limits>
#include <random>
#include <stdexcept>
#include <uvms/control/estimator.hpp>
#include <uvms/control/mpc.hpp>

namespace {

using uvms::estimator::Config;
using uvms::estimator::Mat8;
using uvms::estimator::PerturbationEstimator;
using uvms::plant::Mat4;
using uvms::plant::Vec4;

constexpr double kK1 = 10.0 / 3.0;  // t_d = 1 s
constexpr double kK2 = 2.5;

Config randomConfig(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.2, 5.0);
  Config c;
  for (int i = 0; i < 4; ++i) {
    c.phi_e(i) = u(rng);
    c.phi_ed(i) = u(rng);
  }
  // A full (non-diagonal) symmetric positive definite xi, so the test covers coupling.
  Mat4 a = Mat4::Zero();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) a(i, j) = 0.3 * (u(rng) - 2.6) / 2.4;
  c.xi = 1e-4 * (a * a.transpose() + Mat4::Identity());
  return c;
}

Mat4 randomSpd(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat4 a;
  for (int i = 0; i < 16; ++i) a(i) = u(rng);
  return a * a.transpose() + 20.0 * Mat4::Identity();
}

TEST(Estimator, LyapunovSolutionIsSymmetricPositiveDefiniteAndAlphaHurwitz) {
  std::mt19937 rng(11u);
  for (const double td : {0.5, 1.0, 2.0}) {
    const uvms::mpc::MpcLaw law(uvms::control::NominalModel{}, td);
    const Config config = randomConfig(rng);
    const PerturbationEstimator est(config, law.k1(), law.k2());
    EXPECT_LE(est.lyapunovResidual(), 1e-12);
    const Mat8& psi = est.psi();
    EXPECT_LE((psi - psi.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    const Eigen::SelfAdjointEigenSolver<Mat8> sym(psi);
    EXPECT_GT(sym.eigenvalues().minCoeff(), 0.0);
    const Eigen::EigenSolver<Mat8> es(est.alpha());
    EXPECT_LT(es.eigenvalues().real().maxCoeff(), 0.0);
    // Independent recomputation of the residual (the accessor could lie).
    Mat8 phi = Mat8::Zero();
    phi.diagonal() << config.phi_e, config.phi_ed;
    const Mat8 res = est.alpha().transpose() * psi + psi * est.alpha() + phi;
    EXPECT_LE(res.cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Estimator, PerAxisPsiMatchesTheHandSolvedTwoByTwo) {
  // For alpha_i = [[0, 1], [-k1, -k2]], phi_i = diag(p, r): psi_i = [[k1 c + k2 b, b], [b, c]]
  // with b = p / (2 k1), c = (b + r / 2) / k2 (docs/control.md).
  std::mt19937 rng(12u);
  const Config config = randomConfig(rng);
  const PerturbationEstimator est(config, kK1, kK2);
  for (int i = 0; i < 4; ++i) {
    const double b = config.phi_e(i) / (2.0 * kK1);
    const double c = (b + 0.5 * config.phi_ed(i)) / kK2;
    EXPECT_NEAR(est.psi()(i, i), kK1 * c + kK2 * b, 1e-12);
    EXPECT_NEAR(est.psi()(i, 4 + i), b, 1e-12);
    EXPECT_NEAR(est.psi()(4 + i, i), b, 1e-12);
    EXPECT_NEAR(est.psi()(4 + i, 4 + i), c, 1e-12);
  }
}

TEST(Estimator, InvalidConfigurationsThrow) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto with = [](auto mutate) {
    Config c;
    mutate(c);
    return c;
  };
  EXPECT_THROW(PerturbationEstimator(with([](Config& c) { c.phi_e(0) = 0.0; }), kK1, kK2),
               std::invalid_argument);
  EXPECT_THROW(PerturbationEstimator(with([](Config& c) { c.phi_ed(3) = -1.0; }), kK1, kK2),
               std::invalid_argument);
  EXPECT_THROW(PerturbationEstimator(with([&](Config& c) { c.xi(2, 2) = nan; }), kK1, kK2),
               std::invalid_argument);
  EXPECT_THROW(PerturbationEstimator(with([](Config& c) { c.xi(1, 1) = 0.0; }), kK1, kK2),
               std::invalid_argument);
  EXPECT_THROW(PerturbationEstimator(with([](Config& c) { c.xi(0, 1) = 1.0; }), kK1, kK2),
               std::invalid_argument);  // not symmetric
  EXPECT_THROW(PerturbationEstimator(with([](Config& c) { c.limit(0) = 0.0; }), kK1, kK2),
               std::invalid_argument);
  // alpha not Hurwitz: non-positive gains.
  EXPECT_THROW(PerturbationEstimator(Config{}, 0.0, kK2), std::invalid_argument);
  EXPECT_THROW(PerturbationEstimator(Config{}, kK1, -1.0), std::invalid_argument);
  EXPECT_THROW(PerturbationEstimator(Config{}, nan, kK2), std::invalid_argument);
  EXPECT_NO_THROW(PerturbationEstimator(Config{}, kK1, kK2));
}

TEST(Estimator, OneEulerStepIsEq40) {
  std::mt19937 rng(13u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Config config = randomConfig(rng);
  config.shadow_error = true;  // at weight 1 and zero shadow state it must not matter
  PerturbationEstimator est(config, kK1, kK2);
  const Vec4 d0(u(rng), u(rng), u(rng), u(rng));
  est.reset(d0);
  EXPECT_EQ(est.estimate(), d0);
  const Vec4 e(u(rng), u(rng), u(rng), u(rng)), ed(u(rng), u(rng), u(rng), u(rng));
  const Mat4 M = randomSpd(rng);
  const Eigen::LLT<Mat4> llt(M);
  const double dt = 1e-3;
  est.update(e, ed, llt, 1.0, dt);
  // Hand-computed: delta' = xi^-1 M^-1 (b e + c ed) per axis (psi's lower block row).
  Vec4 g;
  for (int i = 0; i < 4; ++i) {
    const double b = config.phi_e(i) / (2.0 * kK1);
    const double c = (b + 0.5 * config.phi_ed(i)) / kK2;
    g(i) = b * e(i) + c * ed(i);
  }
  const Vec4 expected = d0 + dt * config.xi.inverse() * (M.inverse() * g);
  EXPECT_LT((est.estimate() - expected).cwiseAbs().maxCoeff(),
            1e-12 * std::max(1.0, expected.cwiseAbs().maxCoeff()));
  EXPECT_GT((est.estimate() - d0).norm(), 0.0);
}

TEST(Estimator, ShadowErrorAddsTheUnappliedShareResponse) {
  std::mt19937 rng(14u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Config config = randomConfig(rng);
  Config plain = config;
  plain.shadow_error = false;
  PerturbationEstimator shadow(config, kK1, kK2), paper(plain, kK1, kK2);
  const Vec4 d0(u(rng), u(rng), u(rng), u(rng));
  shadow.reset(d0);
  paper.reset(d0);
  const Vec4 e(u(rng), u(rng), u(rng), u(rng)), ed(u(rng), u(rng), u(rng), u(rng));
  const Mat4 M = randomSpd(rng);
  const Eigen::LLT<Mat4> llt(M);
  const double dt = 1e-2, w = 0.25;
  // Step 1: shadow state is still zero, so both agree.
  shadow.update(e, ed, llt, w, dt);
  paper.update(e, ed, llt, w, dt);
  EXPECT_EQ(shadow.estimate(), paper.estimate());
  const Vec4 d1 = shadow.estimate();
  // After step 1: e~_c = dt * [0; M^-1 (-(1 - w) d0)]. Step 2 integrates e~ + e~_c.
  const Vec4 ec_d = dt * (M.inverse() * (-(1.0 - w) * d0));
  shadow.update(e, ed, llt, w, dt);
  Vec4 g;
  for (int i = 0; i < 4; ++i) {
    const double b = config.phi_e(i) / (2.0 * kK1);
    const double c = (b + 0.5 * config.phi_ed(i)) / kK2;
    g(i) = b * e(i) + c * (ed(i) + ec_d(i));
  }
  const Vec4 expected = d1 + dt * config.xi.inverse() * (M.inverse() * g);
  EXPECT_LT((shadow.estimate() - expected).cwiseAbs().maxCoeff(),
            1e-12 * std::max(1.0, expected.cwiseAbs().maxCoeff()));
  paper.update(e, ed, llt, w, dt);
  EXPECT_GT((shadow.estimate() - paper.estimate()).norm(), 0.0);
}

TEST(Estimator, EstimateIsClampedToTheLimit) {
  Config config;
  config.limit = Vec4(1.0, 2.0, 3.0, 4.0);
  config.xi = 1e-9 * Mat4::Identity();  // huge rate so one step overshoots every limit
  PerturbationEstimator est(config, kK1, kK2);
  const Eigen::LLT<Mat4> llt(Mat4::Identity());
  est.update(Vec4(1.0, -1.0, 1.0, -1.0), Vec4::Zero(), llt, 1.0, 1e-3);
  EXPECT_EQ(est.estimate(), Vec4(1.0, -2.0, 3.0, -4.0));
}

TEST(Estimator, DesignXiGivesTheDocumentedLoopGain) {
  const uvms::control::NominalModel nominal;
  const Mat4 xi = uvms::estimator::designXi(nominal, 50.0);
  const uvms::plant::Model model(nominal.params);
  Mat4 M;
  model.massMatrix(Vec4::Zero(), nominal.params.link_mass, M);
  // At q = 0 the estimator's gain on (b e + c ed) in acceleration units, M^-1 xi^-1 M^-1,
  // must be gamma I: every axis gets the same decoupled third-order loop.
  const Mat4 gain = M.inverse() * xi.inverse() * M.inverse();
  EXPECT_LT((gain - 50.0 * Mat4::Identity()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((xi - xi.transpose()).cwiseAbs().maxCoeff(), 1e-18);
  EXPECT_GT(std::abs(xi(2, 3)), 0.0);  // the coupling is really in xi
  // The diagonal approximation matches only the diagonal of the per-axis rule.
  const Mat4 diag = uvms::estimator::designXiDiagonal(nominal, 50.0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(1.0 / (diag(i, i) * M(i, i) * M(i, i)), 50.0, 1e-9);
  EXPECT_THROW(uvms::estimator::designXi(nominal, 0.0), std::invalid_argument);
}

}  // namespace
