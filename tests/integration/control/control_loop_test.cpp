// Closed loop: uvms::rmpf::Controller driving uvms::plant::Plant at 1 ms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>
#include <uvms/control/rmpf.hpp>

namespace {

using uvms::control::Reference;
using uvms::plant::Mat4;
using uvms::plant::State;
using uvms::plant::Vec4;
using uvms::rmpf::CompensationConfig;
using uvms::rmpf::ControlOutput;
using uvms::rmpf::Controller;

constexpr double kDt = 1e-3;

CompensationConfig defaultConfig(bool shadow = true) {
  CompensationConfig config;
  config.prediction_time = 1.0;
  config.estimator.xi = uvms::estimator::designXi(config.nominal);
  config.estimator.shadow_error = shadow;
  return config;
}

struct Loop {
  uvms::plant::Plant plant;
  Controller controller;
  State x;
  long k = 0;
  ControlOutput out;
  Loop(const CompensationConfig& config, const uvms::plant::PlantOptions& options)
      : plant(config.nominal.params, options), controller(config) {}
  // One control period: controller at t_k, plant advanced to t_k+1 with the command held.
  void step(const Reference& r, double weight, const Vec4& d) {
    const double t = static_cast<double>(k) * kDt;
    controller.step(x, r, weight, kDt, out);
    plant.step(x, t, kDt, out.tau, d);
    ++k;
  }
};

uvms::plant::PlantOptions constantMass() {
  uvms::plant::PlantOptions o;
  o.mass_variation = false;
  return o;
}

Reference setpoint() {
  Reference r;
  r.q << 0.5, -0.3, 0.2, 0.4;
  return r;
}

const Vec4 kDisturbance(20.0, -15.0, 5.0, 3.0);  // [N, N, N m, N m]

TEST(ControlLoop, ConstantDisturbanceRmpfRemovesTheOffsetMpcKeepsTheAnalyticOne) {
  const Reference r = setpoint();
  const long steps = 60000;  // 60 s: the slowest coupled estimator mode has ~7 s time constant
  Loop rmpf(defaultConfig(), constantMass());
  Loop mpc(defaultConfig(), constantMass());
  for (long k = 0; k < steps; ++k) {
    rmpf.step(r, 1.0, kDisturbance);
    mpc.step(r, 0.0, kDisturbance);
  }
  const Vec4 e_rmpf = rmpf.x.q - r.q;
  const Vec4 e_mpc = mpc.x.q - r.q;
  // Analytic MPC offset: at rest, M^(q_ss)(-K1 e) + h(q_ss) = h(q_ss) - d  =>  e = M^-1 d / K1.
  Mat4 M;
  mpc.controller.mpc().model().massMatrix(mpc.x.q, defaultConfig().nominal.params.link_mass, M);
  const Vec4 e_ss = M.llt().solve(kDisturbance) / mpc.controller.mpc().k1();
  std::printf("RMPF final |e| = [%.3e %.3e %.3e %.3e]\n", std::abs(e_rmpf(0)),
              std::abs(e_rmpf(1)), std::abs(e_rmpf(2)), std::abs(e_rmpf(3)));
  std::printf("MPC final e = [%.6f %.6f %.6f %.6f], analytic [%.6f %.6f %.6f %.6f]\n",
              e_mpc(0), e_mpc(1), e_mpc(2), e_mpc(3), e_ss(0), e_ss(1), e_ss(2), e_ss(3));
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(std::abs(e_rmpf(i)), 1e-5) << uvms::plant::kAxisNames[i];
    EXPECT_NEAR(e_mpc(i), e_ss(i), 1e-3 * std::abs(e_ss(i))) << uvms::plant::kAxisNames[i];
    EXPECT_GT(std::abs(e_mpc(i)), 100.0 * std::abs(e_rmpf(i)));
  }
  // With nominal = true model and constant mass, delta = d (docs/control.md).
  const Vec4 est_err = rmpf.out.compensation.delta_est - kDisturbance;
  std::printf("RMPF final delta_est - d = [%.2e %.2e %.2e %.2e]\n", est_err(0), est_err(1),
              est_err(2), est_err(3));
  EXPECT_LT(est_err.cwiseAbs().maxCoeff(), 1e-3 * kDisturbance.norm());
}

TEST(ControlLoop, ShadowErrorKeepsTheEstimateRightUnderMpcAndTheBlendIsBumpless) {
  const Reference r = setpoint();
  const long half = 20000, steps = 40000;
  Loop shadow(defaultConfig(true), constantMass());
  Loop paper(defaultConfig(false), constantMass());
  // Lyapunov bound (eq. 37 in shadow coordinates): with nominal = true model, delta = d is
  // constant and V = z^T psi z + e_d^T xi e_d never grows in continuous time, even with
  // M^(q) varying; z starts as e~(0) (zero shadow state), e_d(0) = d.
  const auto& est = shadow.controller.compensator().estimator();
  const uvms::control::Mat4 xi = est.config().xi;
  uvms::estimator::Vec8 z0;
  z0 << shadow.x.q - r.q, shadow.x.qd - r.qd;
  const double v0 = z0.dot(est.psi() * z0) + kDisturbance.dot(xi * kDisturbance);
  double shadow_max = 0.0, shadow_late_max = 0.0, estimate_energy_max = 0.0;
  Vec4 paper_mid = Vec4::Zero();
  for (long k = 0; k < steps; ++k) {
    if (k == half) paper_mid = paper.controller.compensator().estimator().estimate();
    shadow.step(r, 0.0, kDisturbance);
    paper.step(r, 0.0, kDisturbance);
    const Vec4 est_k = shadow.out.compensation.delta_est;
    shadow_max = std::max(shadow_max, est_k.cwiseAbs().maxCoeff());
    if (k >= half) shadow_late_max = std::max(shadow_late_max, est_k.cwiseAbs().maxCoeff());
    const Vec4 ed = kDisturbance - est_k;
    estimate_energy_max = std::max(estimate_energy_max, ed.dot(xi * ed));
  }
  const Vec4 shadow_end = shadow.controller.compensator().estimator().estimate();
  const Vec4 paper_end = paper.controller.compensator().estimator().estimate();
  std::printf("MPC mode, 40 s: shadow estimate [%.4f %.4f %.4f %.4f] (max |.| %.3f)\n",
              shadow_end(0), shadow_end(1), shadow_end(2), shadow_end(3), shadow_max);
  std::printf("MPC mode: plain estimate at 20 s [%.1f %.1f %.1f %.1f], 40 s [%.1f %.1f %.1f %.1f]\n",
              paper_mid(0), paper_mid(1), paper_mid(2), paper_mid(3), paper_end(0), paper_end(1),
              paper_end(2), paper_end(3));
  EXPECT_LT((shadow_end - kDisturbance).cwiseAbs().maxCoeff(), 1e-3 * kDisturbance.norm());
  std::printf("max e_d^T xi e_d %.4f <= V(0) %.4f; max |estimate| over 20-40 s %.3f\n",
              estimate_energy_max, v0, shadow_late_max);
  EXPECT_LE(estimate_energy_max, 1.01 * v0);
  EXPECT_LT(shadow_late_max, 1.05 * kDisturbance.cwiseAbs().maxCoeff());
  // Without the shadow error the estimator integrates the constant MPC offset: it winds up.
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(std::abs(paper_end(i)), 1.5 * std::abs(paper_mid(i))) << i;
  }
  EXPECT_GT(paper_end.cwiseAbs().maxCoeff(), 10.0 * kDisturbance.cwiseAbs().maxCoeff());

  // Switch MPC -> RMPF with a 0.5 s blend; record the per-step change of the command.
  const long blend_steps = 500;
  const uvms::rmpf::BlendRamp ramp{0.0, 1.0, shadow.k, blend_steps};
  Loop hard = shadow;  // same state, switched at once, for comparison
  // Element 0: the last command of the MPC phase.
  std::vector<Vec4> tau{shadow.out.tau}, tau_hard{shadow.out.tau};
  std::vector<double> total_max;
  for (long i = 0; i < 3 * blend_steps; ++i) {
    const long k = shadow.k;
    shadow.step(r, ramp.at(k), kDisturbance);
    hard.step(r, 1.0, kDisturbance);
    tau.push_back(shadow.out.tau);
    tau_hard.push_back(hard.out.tau);
    total_max.push_back(shadow.out.compensation.total.cwiseAbs().maxCoeff());
  }
  auto maxStep = [](const std::vector<Vec4>& v, std::size_t from, std::size_t to) {
    double m = 0.0;
    for (std::size_t i = from + 1; i < to; ++i) m = std::max(m, (v[i] - v[i - 1]).cwiseAbs().maxCoeff());
    return m;
  };
  const std::size_t n = static_cast<std::size_t>(blend_steps);
  // tau[i] is the command of blend step i - 1; the blend spans tau[0..n+1].
  const double blended = maxStep(tau, 0, n + 2);
  // Slope bound: the weight rises 1/blend_steps per step, so the weighted compensation's share
  // changes by at most max|total| / blend_steps per step.
  const double slope = *std::max_element(total_max.begin(), total_max.begin() + n + 1) /
                       static_cast<double>(blend_steps);
  // Normal per-step variation: the largest step in the 0.5 s after the blend (weight fixed at
  // 1, the loop still recovering from the MPC offset: the same closed-loop transient, no ramp).
  const double normal = maxStep(tau, n + 1, 2 * n + 1);
  const double hard_jump = maxStep(tau_hard, 0, 2);
  std::printf("blend: max |dtau| %.4f, slope bound %.4f + normal variation %.4f; hard switch "
              "jump %.3f\n", blended, slope, normal, hard_jump);
  EXPECT_LE(blended, slope + normal);
  EXPECT_GT(hard_jump, 0.9 * kDisturbance.cwiseAbs().maxCoeff());
  EXPECT_LT(blended, 0.05 * hard_jump);
  // And RMPF then removes the offset.
  for (long i = 0; i < 40000; ++i) shadow.step(r, 1.0, kDisturbance);
  EXPECT_LT((shadow.x.q - r.q).cwiseAbs().maxCoeff(), 1e-5);
}

// Sec. V's reference: circle in X-Z, exponential pitch and link.
Reference paperReference(double t) {
  const double w = M_PI / 5.0, ex = std::exp(-t / 2.0);
  Reference r;
  r.q << std::sin(w * t), std::cos(w * t), M_PI * (1.0 - ex), M_PI * (1.0 - ex);
  r.qd << w * std::cos(w * t), -w * std::sin(w * t), M_PI / 2.0 * ex, M_PI / 2.0 * ex;
  r.qdd << -w * w * std::sin(w * t), -w * w * std::cos(w * t), -M_PI / 4.0 * ex,
      -M_PI / 4.0 * ex;
  return r;
}

TEST(ControlLoop, PaperReferenceStaysFiniteWithMassVariationAndDisturbance) {
  double rms[2] = {0.0, 0.0};
  for (const double weight : {0.0, 1.0}) {
    Loop loop(defaultConfig(), uvms::plant::PlantOptions{});  // m_l(t) varies, drag, gravity
    double sq = 0.0, worst = 0.0;
    Vec4 sq_axis = Vec4::Zero();
    bool finite = true;
    const long steps = 20000;
    for (long k = 0; k < steps; ++k) {
      const double t = static_cast<double>(k) * kDt;
      const Vec4 d(10.0 * std::sin(0.5 * t), 10.0 * std::cos(0.3 * t), 2.0 * std::sin(t),
                   t < 10.0 ? 2.0 : -2.0 * std::sin(2.0 * t));
      const Reference r = paperReference(t);
      loop.step(r, weight, d);
      finite = finite && loop.out.tau.allFinite() && loop.x.q.allFinite() &&
               loop.x.qd.allFinite() && loop.out.compensation.total.allFinite();
      const Vec4 e = loop.x.q - paperReference(t + kDt).q;
      if (t >= 10.0) {
        sq += e.squaredNorm();
        sq_axis += e.cwiseAbs2();
        worst = std::max(worst, e.cwiseAbs().maxCoeff());
      }
    }
    const Vec4 rms_axis = (sq_axis / 10000.0).cwiseSqrt();
    rms[weight > 0 ? 1 : 0] = std::sqrt(sq / 10000.0);
    std::printf("%s: RMS |e| over 10-20 s %.3e (axes %.3e %.3e %.3e %.3e), max %.3e\n",
                weight > 0 ? "RMPF" : "MPC", rms[weight > 0 ? 1 : 0], rms_axis(0), rms_axis(1),
                rms_axis(2), rms_axis(3), worst);
    EXPECT_TRUE(finite);
  }
  EXPECT_LT(rms[1], rms[0]);
}

}  // namespace
