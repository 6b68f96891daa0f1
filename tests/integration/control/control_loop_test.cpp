// Closed loop: uvms::rmpf::Controller driving uvms::plant::Plant at 1 ms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>
#include <uvms/control/estimator_design.hpp>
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

// The designed estimator at 20 rad/s (the paper scenario's default, docs/control.md §4).
CompensationConfig defaultConfig(bool shadow = true, bool free_response = true) {
  CompensationConfig config;
  config.prediction_time = 1.0;
  const uvms::mpc::MpcLaw law(config.nominal, config.prediction_time);
  config.estimator.gain = Vec4::Constant(uvms::estimator::gainForBandwidth(
      uvms::estimator::axisLoop(law.k1(), law.k2(), 1.0, 1.0), 20.0));
  config.estimator.shadow_error = shadow;
  config.estimator.free_response = free_response;
  return config;
}

struct Loop {
  uvms::plant::Plant plant;
  Controller controller;
  State x;
  long k = 0;
  ControlOutput out;
  uvms::control::Actuation actuation;
  Vec4 limit = Vec4::Constant(1e300);  ///< actuator limit the plant saturates to
  bool report_withheld = true;         ///< false: the plant does not tell what it withheld
  Loop(const CompensationConfig& config, const uvms::plant::PlantOptions& options)
      : plant(config.nominal.params, options), controller(config) {}
  // One control period: controller at t_k, plant advanced to t_k+1 with the command held.
  void step(const Reference& r, double weight, const Vec4& d) {
    const double t = static_cast<double>(k) * kDt;
    controller.step(x, r, actuation, weight, kDt, out);
    const Vec4 applied = out.tau.cwiseMax(-limit).cwiseMin(limit);
    plant.step(x, t, kDt, applied, d);
    actuation = {applied, report_withheld ? (out.tau - applied).eval() : Vec4::Zero().eval(), false};
    ++k;
  }
  const uvms::estimator::PerturbationEstimator& estimator() const {
    return controller.compensator().estimator();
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
  const long steps = 30000;  // 30 s: the estimate's slow real mode has a ~2 s time constant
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
  Loop paper(defaultConfig(false, false), constantMass());
  // Lyapunov bound (eq. 37 in shadow and acceleration coordinates): with nominal = true model,
  // a = M^-1 d and V = z^T psi z + e_a^T G^-1 e_a, e_a = a - a^, never grows while a is
  // constant; z starts at zero (free-response subtraction), e_a(0) = M^(q0)^-1 d. Here q moves
  // to the setpoint, so a drifts a little; the bound allows 5 % for it.
  const auto& est = shadow.estimator();
  const Vec4 g_inv = est.config().gain.cwiseInverse();
  auto nominalMass = [&](const Loop& l) {
    Mat4 M;
    l.controller.mpc().model().massMatrix(l.x.q, defaultConfig().nominal.params.link_mass, M);
    return M;
  };
  const Vec4 a0 = nominalMass(shadow).llt().solve(kDisturbance);
  const double v0 = a0.dot(g_inv.cwiseProduct(a0));
  double shadow_max = 0.0, shadow_late_max = 0.0, estimate_energy_max = 0.0;
  Vec4 paper_mid = Vec4::Zero();
  for (long k = 0; k < steps; ++k) {
    if (k == half) paper_mid = paper.estimator().estimate(nominalMass(paper));
    shadow.step(r, 0.0, kDisturbance);
    paper.step(r, 0.0, kDisturbance);
    const Vec4 est_k = shadow.out.compensation.delta_est;
    shadow_max = std::max(shadow_max, est_k.cwiseAbs().maxCoeff());
    if (k >= half) shadow_late_max = std::max(shadow_late_max, est_k.cwiseAbs().maxCoeff());
    const Vec4 ea = nominalMass(shadow).llt().solve(kDisturbance - est_k);
    estimate_energy_max = std::max(estimate_energy_max, ea.dot(g_inv.cwiseProduct(ea)));
  }
  const Vec4 shadow_end = shadow.estimator().estimate(nominalMass(shadow));
  const Vec4 paper_end = paper.estimator().estimate(nominalMass(paper));
  std::printf("MPC mode, 40 s: shadow estimate [%.4f %.4f %.4f %.4f] (max |.| %.3f)\n",
              shadow_end(0), shadow_end(1), shadow_end(2), shadow_end(3), shadow_max);
  std::printf("MPC mode: plain estimate at 20 s [%.1f %.1f %.1f %.1f], 40 s [%.1f %.1f %.1f %.1f]\n",
              paper_mid(0), paper_mid(1), paper_mid(2), paper_mid(3), paper_end(0), paper_end(1),
              paper_end(2), paper_end(3));
  EXPECT_LT((shadow_end - kDisturbance).cwiseAbs().maxCoeff(), 1e-3 * kDisturbance.norm());
  std::printf("max e_a^T G^-1 e_a %.4g <= V(0) %.4g; max |estimate| over 20-40 s %.3f\n",
              estimate_energy_max, v0, shadow_late_max);
  EXPECT_LE(estimate_energy_max, 1.05 * v0);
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

// The initial error is not a perturbation (docs/control.md §3). Where the sampled loop is
// exactly the nominal linear one (exact model, no drag, no link added mass, constant mass,
// pitch and link at rest on their setpoint, so M^ and h are constant and C q' = 0 while X and
// Z move), the free-response subtraction leaves the estimate at zero to rounding; without it
// the estimator integrates the transient.
TEST(ControlLoop, FreeResponseLeavesTheEstimateAtZeroAfterALargeInitialError) {
  CompensationConfig config = defaultConfig();
  config.nominal.params.added_mass[uvms::plant::kLink] = 0.0;
  config.nominal.drag = false;
  CompensationConfig plain = config;
  plain.estimator.free_response = false;
  uvms::plant::PlantOptions options = constantMass();
  options.drag = false;
  Loop loop(config, options), unsubtracted(plain, options);
  const Reference r = setpoint();
  for (Loop* l : {&loop, &unsubtracted}) {
    l->x.q = r.q;
    l->x.q(uvms::plant::kX) += 0.8;  // 0.8 m and 1.2 m off in surge and heave
    l->x.q(uvms::plant::kZ) -= 1.2;
  }
  double worst = 0.0, worst_plain = 0.0;
  for (long k = 0; k < 10000; ++k) {
    loop.step(r, 1.0, Vec4::Zero());
    unsubtracted.step(r, 1.0, Vec4::Zero());
    worst = std::max(worst, loop.out.compensation.delta_est.cwiseAbs().maxCoeff());
    worst_plain = std::max(worst_plain, unsubtracted.out.compensation.delta_est.cwiseAbs().maxCoeff());
  }
  std::printf("max |delta_est| after a 1.2 m initial error: %.3e N with the free response "
              "subtracted, %.3f N without\n", worst, worst_plain);
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(worst_plain, 1.0);
  // And the loop still converges: after 10 s the MPC poles (-1.25 1/s) leave ~1e-5 of 1.2 m.
  EXPECT_LT((loop.x.q - r.q).cwiseAbs().maxCoeff(), 1e-4);
}

// The same on the paper's reference with every nonlinearity of the model (drag, Coriolis,
// M^(q) turning with pitch and link by pi): the sampled loop is no longer exactly the
// nominal one, so what remains is the sampling residual. Criterion: the subtraction removes
// at least 99 % of the peak estimate the initial error winds up without it.
TEST(ControlLoop, FreeResponseRemovesTheStartUpWindUpOnThePaperReference) {
  Loop loop(defaultConfig(), constantMass());
  Loop unsubtracted(defaultConfig(true, false), constantMass());
  double worst = 0.0, worst_plain = 0.0;
  for (long k = 0; k < 20000; ++k) {
    const Reference r = paperReference(static_cast<double>(k) * kDt);
    loop.step(r, 1.0, Vec4::Zero());
    unsubtracted.step(r, 1.0, Vec4::Zero());
    worst = std::max(worst, loop.out.compensation.delta_est.cwiseAbs().maxCoeff());
    worst_plain = std::max(worst_plain, unsubtracted.out.compensation.delta_est.cwiseAbs().maxCoeff());
  }
  std::printf("paper reference, exact model, no disturbance: max |delta_est| %.4g N with the "
              "free response subtracted, %.4g N without\n", worst, worst_plain);
  EXPECT_LT(worst, 0.01 * worst_plain);
}

// Saturation (docs/control.md §3): what the actuators withhold joins the shadow error, so the
// estimator does not integrate it. Criterion: with the withheld force reported, the estimate
// peaks no higher than in the same run with unlimited actuators (plus 25 %: the trajectories
// differ) and converges to the disturbance; a plant that does not report it winds the
// estimate up by orders of magnitude.
TEST(ControlLoop, SaturationDoesNotWindTheEstimateUp) {
  const Reference r = setpoint();
  // Limits above the static loads at the setpoint (Z 98 N, pitch 136 N m, link 45 N m of
  // link weight) so the setpoint can be held, far below what the initial error asks for.
  const Vec4 d(8.0, -6.0, 2.0, 1.5);
  const Vec4 limit(40.0, 150.0, 200.0, 70.0);
  Loop reported(defaultConfig(), constantMass()), silent(defaultConfig(), constantMass()),
      unlimited(defaultConfig(), constantMass());
  silent.report_withheld = false;
  double saturated_steps = 0.0;
  Vec4 peak = Vec4::Zero(), peak_silent = Vec4::Zero(), peak_unlimited = Vec4::Zero();
  for (Loop* l : {&reported, &silent, &unlimited}) {
    if (l != &unlimited) l->limit = limit;
    l->x.q = r.q + Vec4(2.0, -2.0, 0.5, 0.5);  // far off: the command saturates for a while
  }
  for (long k = 0; k < 30000; ++k) {
    reported.step(r, 1.0, d);
    silent.step(r, 1.0, d);
    unlimited.step(r, 1.0, d);
    if (!reported.actuation.withheld.isZero()) saturated_steps += 1.0;
    peak = peak.cwiseMax(reported.out.compensation.delta_est.cwiseAbs());
    peak_silent = peak_silent.cwiseMax(silent.out.compensation.delta_est.cwiseAbs());
    peak_unlimited = peak_unlimited.cwiseMax(unlimited.out.compensation.delta_est.cwiseAbs());
  }
  std::printf("saturated for %.3f s; peak |delta_est| reported [%.2f %.2f %.2f %.2f], "
              "unlimited actuators [%.2f %.2f %.2f %.2f], not reported [%.3g %.3g %.3g %.3g], "
              "|d| [%.1f %.1f %.1f %.1f]\n",
              saturated_steps * kDt, peak(0), peak(1), peak(2), peak(3), peak_unlimited(0),
              peak_unlimited(1), peak_unlimited(2), peak_unlimited(3), peak_silent(0),
              peak_silent(1), peak_silent(2), peak_silent(3), std::abs(d(0)), std::abs(d(1)),
              std::abs(d(2)), std::abs(d(3)));
  EXPECT_GT(saturated_steps * kDt, 0.2);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(peak(i), 1.25 * peak_unlimited(i)) << uvms::plant::kAxisNames[i];
    EXPECT_GT(peak_silent(i), 100.0 * peak(i)) << uvms::plant::kAxisNames[i];
  }
  EXPECT_LT((reported.out.compensation.delta_est - d).cwiseAbs().maxCoeff(), 1e-3 * d.norm());
  EXPECT_LT((reported.x.q - r.q).cwiseAbs().maxCoeff(), 1e-5);
}

}  // namespace

namespace {

// The controller falls back to plain MPC (the service's compensation refused or expired)
// while the compensator was told weight 1. Told what was applied (the command's departure
// from the blend reaches it as withheld, like saturation), the estimate stays the
// perturbation; not told, it integrates the loop it is not in and winds up to its limit,
// past what a reader accepts (2 x (actuator + disturbance limit)), so every later
// compensation would be refused: a lasting plain-MPC fallback.
TEST(ControlLoop, AFallbackToPlainMpcToldToTheEstimatorDoesNotWindItUp) {
  const Reference r = setpoint();
  Loop clean(defaultConfig(), constantMass()), told(defaultConfig(), constantMass()),
      silent(defaultConfig(), constantMass());
  Vec4 peak_clean = Vec4::Zero(), peak_told = Vec4::Zero(), peak_silent = Vec4::Zero();
  for (long k = 0; k < 40000; ++k) {
    const bool fallback = k >= 10000 && k < 20000;  // 10 s of plain MPC from 10 s
    for (Loop* l : {&clean, &told, &silent}) {
      const double t = static_cast<double>(l->k) * kDt;
      l->controller.step(l->x, r, l->actuation, 1.0, kDt, l->out);
      const Vec4 applied = fallback && l != &clean ? l->out.tau_mpc : l->out.tau;
      l->plant.step(l->x, t, kDt, applied, kDisturbance);
      const Vec4 withheld = l == &silent ? Vec4::Zero() : (l->out.tau - applied).eval();
      l->actuation = {applied, withheld, false};
      ++l->k;
    }
    peak_clean = peak_clean.cwiseMax(clean.out.compensation.delta_est.cwiseAbs());
    peak_told = peak_told.cwiseMax(told.out.compensation.delta_est.cwiseAbs());
    peak_silent = peak_silent.cwiseMax(silent.out.compensation.delta_est.cwiseAbs());
  }
  std::printf("10 s plain-MPC fallback: peak |delta_est| told [%.2f %.2f %.2f %.2f], no fallback [%.2f %.2f %.2f "
              "%.2f], not told [%.3g %.3g %.3g %.3g]\n",
              peak_told(0), peak_told(1), peak_told(2), peak_told(3), peak_clean(0), peak_clean(1), peak_clean(2),
              peak_clean(3), peak_silent(0), peak_silent(1), peak_silent(2), peak_silent(3));
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(peak_told(i), 1.25 * peak_clean(i)) << uvms::plant::kAxisNames[i];
    EXPECT_GT(peak_silent(i), 100.0 * peak_clean(i)) << uvms::plant::kAxisNames[i];
  }
  EXPECT_LT((told.out.compensation.delta_est - kDisturbance).cwiseAbs().maxCoeff(), 1e-3 * kDisturbance.norm());
}

}  // namespace
