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
  for (int i = 0; i < 4; ++i) c.gain(i) = 100.0 * u(rng);
  return c;
}

Mat4 randomSpd(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat4 a;
  for (int i = 0; i < 16; ++i) a(i) = u(rng);
  return a * a.transpose() + 20.0 * Mat4::Identity();
}

const Mat4 kM0 = (Mat4() << 122, 0, 0, 0, 0, 123, 31.5, 10.5, 0, 31.5, 90, 17.5, 0, 10.5, 17.5, 7)
                     .finished();  // the paper vehicle's nominal M^ at q = 0
const uvms::control::Actuation kNothingWithheld;

// psi's lower-row combination b e + c ed per axis (docs/control.md §2).
Vec4 psiRow(const Config& config, const Vec4& e, const Vec4& ed) {
  Vec4 g;
  for (int i = 0; i < 4; ++i) {
    const double b = config.phi_e(i) / (2.0 * kK1);
    const double c = (b + 0.5 * config.phi_ed(i)) / kK2;
    g(i) = b * e(i) + c * ed(i);
  }
  return g;
}

TEST(Estimator, LyapunovSolutionIsSymmetricPositiveDefiniteAndAlphaHurwitz) {
  std::mt19937 rng(11u);
  for (const double td : {0.5, 1.0, 2.0}) {
    const uvms::mpc::MpcLaw law(uvms::control::NominalModel{}, td);
    const Config config = randomConfig(rng);
    const PerturbationEstimator est(config, law.k1(), law.k2(), kM0);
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
  const PerturbationEstimator est(config, kK1, kK2, kM0);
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
  auto make = [](const Config& c, double k1, double k2, const Mat4& m0 = kM0) {
    return PerturbationEstimator(c, k1, k2, m0);
  };
  EXPECT_THROW(make(with([](Config& c) { c.phi_e(0) = 0.0; }), kK1, kK2), std::invalid_argument);
  EXPECT_THROW(make(with([](Config& c) { c.phi_ed(3) = -1.0; }), kK1, kK2), std::invalid_argument);
  EXPECT_THROW(make(with([&](Config& c) { c.gain(2) = nan; }), kK1, kK2), std::invalid_argument);
  EXPECT_THROW(make(with([](Config& c) { c.gain(1) = 0.0; }), kK1, kK2), std::invalid_argument);
  EXPECT_THROW(make(with([](Config& c) { c.limit(0) = 0.0; }), kK1, kK2), std::invalid_argument);
  EXPECT_THROW(make(Config{}, kK1, kK2, -Mat4::Identity()), std::invalid_argument);
  // alpha not Hurwitz: non-positive gains.
  EXPECT_THROW(make(Config{}, 0.0, kK2), std::invalid_argument);
  EXPECT_THROW(make(Config{}, kK1, -1.0), std::invalid_argument);
  EXPECT_THROW(make(Config{}, nan, kK2), std::invalid_argument);
  EXPECT_NO_THROW(make(Config{}, kK1, kK2));
}

TEST(Estimator, OneEulerStepIsEq40InEitherForm) {
  std::mt19937 rng(13u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Config config = randomConfig(rng);
  config.free_response = false;  // zero shadow state: the step is eq. 40 itself
  Config paper = config;
  paper.form = uvms::estimator::Form::kPaper;
  PerturbationEstimator accel(config, kK1, kK2, kM0), printed(paper, kK1, kK2, kM0);
  const Vec4 e(u(rng), u(rng), u(rng), u(rng)), ed(u(rng), u(rng), u(rng), u(rng));
  const Mat4 M = randomSpd(rng);
  const Eigen::LLT<Mat4> llt(M);
  const double dt = 1e-3;
  EXPECT_EQ(accel.estimate(M), Vec4::Zero());
  accel.update(e, ed, M, llt, Vec4::Zero(), kNothingWithheld, dt);
  printed.update(e, ed, M, llt, Vec4::Zero(), kNothingWithheld, dt);
  const Vec4 g = psiRow(config, e, ed);
  // Acceleration form: a^' = G (b e + c ed), delta_est = M^ a^.
  const Vec4 expected_accel = M * (dt * config.gain.cwiseProduct(g));
  // Printed form: delta' = xi^-1 M^-1 (b e + c ed), xi^-1 = M0 G M0.
  const Vec4 expected_paper = dt * (kM0 * config.gain.asDiagonal() * kM0) * (M.inverse() * g);
  EXPECT_LT((accel.estimate(M) - expected_accel).cwiseAbs().maxCoeff(),
            1e-12 * expected_accel.cwiseAbs().maxCoeff());
  EXPECT_LT((printed.estimate(M) - expected_paper).cwiseAbs().maxCoeff(),
            1e-12 * expected_paper.cwiseAbs().maxCoeff());
  // The two agree where the printed xi was designed, M^ = M0.
  PerturbationEstimator a0(config, kK1, kK2, kM0), p0(paper, kK1, kK2, kM0);
  const Eigen::LLT<Mat4> llt0(kM0);
  a0.update(e, ed, kM0, llt0, Vec4::Zero(), kNothingWithheld, dt);
  p0.update(e, ed, kM0, llt0, Vec4::Zero(), kNothingWithheld, dt);
  EXPECT_LT((a0.estimate(kM0) - p0.estimate(kM0)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Estimator, ShadowErrorIsTheSampledResponseToTheUnappliedForce) {
  std::mt19937 rng(14u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Config config = randomConfig(rng);
  config.free_response = false;
  PerturbationEstimator est(config, kK1, kK2, kM0);
  const Vec4 e(u(rng), u(rng), u(rng), u(rng)), ed(u(rng), u(rng), u(rng), u(rng));
  const Vec4 unapplied(u(rng), u(rng), u(rng), u(rng));
  const Mat4 M = randomSpd(rng);
  const Eigen::LLT<Mat4> llt(M);
  const double dt = 1e-2;
  est.update(e, ed, M, llt, unapplied, kNothingWithheld, dt);
  // From zero, one held step of a = M^-1 u: e_c = dt^2/2 a, ed_c = dt a.
  const Vec4 a = M.inverse() * unapplied;
  EXPECT_LT((est.shadow().head<4>() - 0.5 * dt * dt * a).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((est.shadow().tail<4>() - dt * a).cwiseAbs().maxCoeff(), 1e-15);
  // The second step integrates e~ + e~_c.
  const Vec4 first = est.estimate(M);
  est.update(e, ed, M, llt, Vec4::Zero(), kNothingWithheld, dt);
  const Vec4 g = psiRow(config, e + 0.5 * dt * dt * a, ed + dt * a);
  const Vec4 expected = first + M * (dt * config.gain.cwiseProduct(g));
  EXPECT_LT((est.estimate(M) - expected).cwiseAbs().maxCoeff(),
            1e-12 * expected.cwiseAbs().maxCoeff());
}

TEST(Estimator, AWithheldForceReportedOneStepLateActsAsIfKnownAtOnce) {
  std::mt19937 rng(15u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Config config = randomConfig(rng);
  PerturbationEstimator late(config, kK1, kK2, kM0), known(config, kK1, kK2, kM0);
  const double dt = 1e-3;
  Vec4 pending = Vec4::Zero();
  for (int k = 0; k < 50; ++k) {
    const Vec4 e(u(rng), u(rng), u(rng), u(rng)), ed(u(rng), u(rng), u(rng), u(rng));
    const Vec4 unapplied(u(rng), u(rng), u(rng), u(rng));
    const Vec4 withheld = 10.0 * Vec4(u(rng), u(rng), u(rng), u(rng));
    const Mat4 M = randomSpd(rng);
    const Eigen::LLT<Mat4> llt(M);
    // `known` gets step k's withheld force with step k; `late` with step k + 1, as the plant
    // reports it with the next state.
    known.update(e, ed, M, llt, unapplied + withheld, kNothingWithheld, dt);
    late.update(e, ed, M, llt, unapplied, {Vec4::Zero(), pending, false}, dt);
    pending = withheld;
    {
      // The late one lags by this step's withheld force only.
      PerturbationEstimator catch_up = late;
      const Vec4 probe = Vec4::Zero();
      catch_up.update(probe, probe, M, llt, Vec4::Zero(), {Vec4::Zero(), pending, false}, dt);
      PerturbationEstimator reference = known;
      reference.update(probe, probe, M, llt, Vec4::Zero(), kNothingWithheld, dt);
      EXPECT_LT((catch_up.shadow() - reference.shadow()).cwiseAbs().maxCoeff(), 1e-12) << k;
      EXPECT_LT((catch_up.estimate(M) - reference.estimate(M)).cwiseAbs().maxCoeff(), 1e-9) << k;
    }
  }
}

// The estimator alone around the nominal sampled loop (the same held-command map the plant
// realises with an exact model): an initial error is not a perturbation, a constant
// perturbation acceleration is found.
TEST(Estimator, FreeResponseIgnoresTheInitialErrorAndAConstantPerturbationIsFound) {
  Config config;
  config.gain = Vec4::Constant(640.0);
  const double dt = 1e-3;
  auto run = [&](const Config& c, const Vec4& a, Vec4& peak) {
    PerturbationEstimator est(c, kK1, kK2, kM0);
    const Eigen::LLT<Mat4> llt(kM0);
    Vec4 e(0.5, -1.0, 0.3, 0.8), ed(-0.6, 0.0, -1.6, -1.6);  // large initial errors
    peak.setZero();
    for (int k = 0; k < 20000; ++k) {
      const Vec4 a_hat = kM0.inverse() * est.estimate(kM0);
      peak = peak.cwiseMax(est.estimate(kM0).cwiseAbs());
      est.update(e, ed, kM0, llt, Vec4::Zero(), kNothingWithheld, dt);
      const Vec4 acc = -kK1 * e - kK2 * ed + a - a_hat;  // e'' of the loop, held over the step
      e += dt * ed + 0.5 * dt * dt * acc;
      ed += dt * acc;
    }
    return kM0.inverse() * est.estimate(kM0);
  };
  Vec4 peak;
  EXPECT_LT(run(config, Vec4::Zero(), peak).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(peak.cwiseAbs().maxCoeff(), 1e-9);
  Config plain = config;
  plain.free_response = false;
  (void)run(plain, Vec4::Zero(), peak);
  EXPECT_GT(peak.cwiseAbs().maxCoeff(), 10.0);  // integrated the initial error as a perturbation
  // Found to within what the slow real mode (about -b/c = -0.58 1/s) leaves after 20 s.
  const Vec4 a(0.2, -0.1, 0.05, 0.3);
  EXPECT_LT((run(config, a, peak) - a).cwiseAbs().maxCoeff(), 1e-5 * a.cwiseAbs().maxCoeff());
}

TEST(Estimator, AHeldStepFreezesTheEstimateAndTheErrorAfterItStartsAfresh) {
  Config config;
  config.gain = Vec4::Constant(640.0);
  PerturbationEstimator est(config, kK1, kK2, kM0);
  const Eigen::LLT<Mat4> llt(kM0);
  const Vec4 e(0.1, 0.2, 0.3, 0.4), ed(0.0, 0.1, 0.0, 0.1);
  est.update(e, ed, kM0, llt, Vec4::Zero(), kNothingWithheld, 1e-3);
  est.update(1.1 * e, ed, kM0, llt, Vec4::Zero(), kNothingWithheld, 1e-3);
  const Vec4 before = est.estimate(kM0);
  const uvms::control::Actuation held{Vec4::Zero(), Vec4::Zero(), true};
  for (int k = 0; k < 10; ++k) est.update(5.0 * e, ed, kM0, llt, Vec4::Zero(), held, 1e-3);
  EXPECT_EQ(est.estimate(kM0), before);
  // First step after the hold: armed with this error, so the shadow is minus it.
  est.update(5.0 * e, ed, kM0, llt, Vec4::Zero(), kNothingWithheld, 1e-3);
  EXPECT_EQ(est.estimate(kM0), before);  // z = 0 at arming: no change
}

TEST(Estimator, EstimateIsClampedToTheLimitInForceUnits) {
  Config config;
  config.limit = Vec4(1.0, 2.0, 3.0, 4.0);
  config.gain = Vec4::Constant(1e9);  // huge rate so one step overshoots every limit
  config.free_response = false;
  for (auto form : {uvms::estimator::Form::kAcceleration, uvms::estimator::Form::kPaper}) {
    config.form = form;
    PerturbationEstimator est(config, kK1, kK2, Mat4::Identity());
    const Mat4 M = 2.0 * Mat4::Identity();
    const Eigen::LLT<Mat4> llt(M);
    est.update(Vec4(1.0, -1.0, 1.0, -1.0), Vec4::Zero(), M, llt, Vec4::Zero(), kNothingWithheld,
               1e-3);
    EXPECT_LT((est.estimate(M) - Vec4(1.0, -2.0, 3.0, -4.0)).cwiseAbs().maxCoeff(), 1e-12);
  }
}

}  // namespace
