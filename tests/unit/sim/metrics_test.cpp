#include <gtest/gtest.h>

#include <cmath>

#include <uvms/sim/metrics.hpp>

namespace uvms::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 0.01;

template <typename F>
RunMetrics run(long n, F fill, double link_switch = 10.0, double window = 10.0,
               const Vec4& travel = Vec4::Zero()) {
  MetricsWindows w;
  w.dt = kDt;
  w.link_switch_time = link_switch;
  w.damping_window = window;
  w.travel = travel;
  w.actuator_limit = Vec4::Constant(2.5);
  MetricsAccumulator acc(w);
  Sample s;
  for (long k = 0; k < n; ++k) {
    s.step = k;
    s.t = static_cast<double>(k) * kDt;
    fill(s);
    acc.consume(s);
  }
  return acc.result();
}

TEST(Metrics, ConstantErrorIntegrals) {
  const long n = 1000;  // 10 s
  const RunMetrics m = run(n, [](Sample& s) {
    s.q_d = Vec4::Constant(std::sin(s.t));
    s.q = s.q_d + (Vec4() << 0.1, -0.2, 0.3, -0.4).finished();
  });
  const double T = n * kDt;
  const double sum_t = kDt * kDt * n * (n - 1) / 2.0;  // left rectangle rule of t dt
  const double c[4] = {0.1, 0.2, 0.3, 0.4};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(m.axes[i].rmse, c[i], 1e-12);
    EXPECT_NEAR(m.axes[i].iae, c[i] * T, 1e-9);
    EXPECT_NEAR(m.axes[i].itae, c[i] * sum_t, 1e-9);
    EXPECT_NEAR(m.axes[i].max_abs_error, c[i], 1e-12);
  }
  EXPECT_EQ(m.samples, n);
}

TEST(Metrics, EnergyTotalVariationPeakAndSaturatedTime) {
  const long n = 500;
  const RunMetrics m = run(n, [](Sample& s) {
    s.tau_applied = Vec4::Constant(3.0);
    s.tau_applied[1] = (s.step % 2 == 0) ? 1.0 : -1.0;  // alternates: |jump| = 2 each step
    s.tau = s.tau_applied;
    s.tau[2] = s.step < 100 ? -4.0 : 1.0;  // beyond the 2.5 limit for 100 steps
  });
  EXPECT_NEAR(m.axes[0].energy, 9.0 * n * kDt, 1e-9);
  EXPECT_EQ(m.axes[0].total_variation, 0.0);
  EXPECT_NEAR(m.axes[1].energy, 1.0 * n * kDt, 1e-9);
  EXPECT_NEAR(m.axes[1].total_variation, 2.0 * (n - 1), 1e-9);
  EXPECT_EQ(m.axes[2].peak_command, 4.0);
  EXPECT_NEAR(m.axes[2].saturated_time, 100 * kDt, 1e-12);
  EXPECT_NEAR(m.axes[0].saturated_time, n * kDt, 1e-12);  // 3 > 2.5 throughout
  EXPECT_EQ(m.axes[1].saturated_time, 0.0);
}

TEST(Metrics, OvershootBeyondTheReferenceEnvelope) {
  const RunMetrics m = run(2001, [](Sample& s) {
    // q_d in [-1, 1]; q peaks at 1.2 and dips to -1.1.
    s.q_d[0] = std::sin(kPi * s.t / 10.0 * 2.0);
    s.q[0] = s.q_d[0] > 0 ? 1.2 * s.q_d[0] : 1.1 * s.q_d[0];
    s.q_d[1] = 1.0;  // inside the envelope on this axis: q never leaves [q_d min, max]
    s.q[1] = 1.0 - 0.5 * std::exp(-s.t);
  });
  EXPECT_NEAR(m.axes[0].overshoot, 0.2 + 0.1, 1e-6);
  EXPECT_NEAR(m.axes[1].overshoot, 0.5, 1e-12);  // min q_d = 1, min q = 0.5
}

TEST(Metrics, LinkRmseAfterSwitch) {
  const RunMetrics m = run(2000, [](Sample& s) {
    s.q[plant::kLink] = s.t < 10.0 - 0.5 * kDt ? 1.0 : 0.5;
  });
  EXPECT_NEAR(m.link_rmse_after_switch, 0.5, 1e-12);
  EXPECT_GT(m.axes[plant::kLink].rmse, 0.5);
}

// A second-order free response e'' + 2 zeta w e' + w^2 e = 0 from e(0) = -1, e'(0) = 0.
void freeResponse(double zeta, double w, double t, double& e, double& ed) {
  if (zeta < 1.0) {
    const double wd = w * std::sqrt(1.0 - zeta * zeta), s = zeta * w;
    e = -std::exp(-s * t) * (std::cos(wd * t) + s / wd * std::sin(wd * t));
    ed = std::exp(-s * t) * (w * w / wd) * std::sin(wd * t);
  } else if (zeta == 1.0) {
    e = -(1.0 + w * t) * std::exp(-w * t);
    ed = w * w * t * std::exp(-w * t);
  } else {
    const double r = w * std::sqrt(zeta * zeta - 1.0);
    const double p1 = -zeta * w + r, p2 = -zeta * w - r;  // e = A e^(p1 t) + B e^(p2 t)
    const double a = p2 / (p1 - p2), b = -1.0 - a;        // e(0) = -1, e'(0) = 0
    e = a * std::exp(p1 * t) + b * std::exp(p2 * t);
    ed = a * p1 * std::exp(p1 * t) + b * p2 * std::exp(p2 * t);
  }
}

TEST(DampingFit, RecoversTheDampingRatioOfSecondOrderResponses) {
  for (const double zeta : {0.3, 0.7, 1.0, 1.5}) {
    for (const double w : {0.8, 2.0, 5.0}) {
      DampingFit fit(1e-3);
      for (long k = 0; k <= 10000; ++k) {
        double e, ed;
        freeResponse(zeta, w, static_cast<double>(k) * 1e-3, e, ed);
        fit.add(e, ed);
      }
      double z = 0.0, omega = 0.0;
      ASSERT_TRUE(fit.result(z, omega)) << zeta << " " << w;
      EXPECT_NEAR(z, zeta, 0.1 * zeta) << "w = " << w;
      EXPECT_NEAR(omega, w, 0.1 * w) << "zeta = " << zeta;
    }
  }
  DampingFit flat(1e-3);
  for (int k = 0; k < 100; ++k) flat.add(0.0, 0.0);
  double z = -1.0, omega = -1.0;
  EXPECT_FALSE(flat.result(z, omega));  // nothing moves: no fit, values untouched
  EXPECT_EQ(z, -1.0);
}

TEST(ReversalMeter, CountsPassesAcrossTheBandAndOvershootOfTheTravel) {
  ReversalMeter m(2.0, 0.02);  // band 0.04
  EXPECT_DOUBLE_EQ(m.band(), 0.04);
  // Lag lobe to -0.5, back to +0.03 (inside the band: no reversal), then a lead of +0.1, a
  // dip to -0.05 and a rise to +0.05: three reversals; the largest lead is 0.1 = 5 % of 2.
  for (double e : {0.0, -0.2, -0.5, -0.1, 0.03, 0.0, 0.1, 0.02, -0.05, 0.05}) m.add(e);
  EXPECT_EQ(m.reversals(), 3);
  EXPECT_DOUBLE_EQ(m.overshoot(), 0.05);
  ReversalMeter down(-1.0, 0.02);  // travel downwards: leading means e < 0
  for (double e : {0.3, 0.01, -0.08}) down.add(e);
  EXPECT_EQ(down.reversals(), 1);
  EXPECT_DOUBLE_EQ(down.overshoot(), 0.08);
  ReversalMeter none(0.0, 0.02);  // no travel: band 0, any sign change counts, no overshoot
  for (double e : {1e-9, -1e-9, 1e-9}) none.add(e);
  EXPECT_EQ(none.reversals(), 2);
  EXPECT_EQ(none.overshoot(), 0.0);
}

TEST(Metrics, PitchDampingAndIdentifiedRatioOverTheWindow) {
  // Pitch error: an underdamped free response (zeta 0.3) inside the 10 s window, a large
  // constant error after it (ignored by both measures).
  const RunMetrics m = run(
      1500,
      [](Sample& s) {
        double e = 0.5, ed = 0.0;
        if (s.t <= 10.0) {
          freeResponse(0.3, 2.0, s.t, e, ed);
          e *= 0.5;
          ed *= 0.5;
        }
        s.q_d[plant::kPitch] = 0.0;
        s.q[plant::kPitch] = e;
        s.qd[plant::kPitch] = ed;
      },
      10.0, 10.0, Vec4(0.0, 0.0, 3.0, 0.0));
  EXPECT_DOUBLE_EQ(m.pitch.travel, 3.0);
  EXPECT_DOUBLE_EQ(m.pitch.band, 0.06);
  // Peaks of 0.5 e^(-0.3*2 t) cos(..): +0.19 lead, then -0.07, +0.03 inside the band.
  EXPECT_EQ(m.pitch.reversals, 2);
  EXPECT_NEAR(m.pitch.overshoot, 0.5 * std::exp(-0.3 * kPi / std::sqrt(1 - 0.09)) / 3.0, 2e-3);
  ASSERT_TRUE(m.axes[plant::kPitch].damping_identified);
  EXPECT_NEAR(m.axes[plant::kPitch].damping_ratio, 0.3, 0.03);
  EXPECT_FALSE(m.axes[plant::kX].damping_identified);  // no error on X
}

TEST(Claims, VerdictsFollowThresholds) {
  RunMetrics mpc, rmpf;
  mpc.link_rmse_after_switch = 0.3;
  rmpf.link_rmse_after_switch = 0.01;
  mpc.pitch.reversals = 2;
  rmpf.pitch.reversals = 0;
  rmpf.pitch.overshoot = 0.01;
  const ClaimThresholds th;
  auto claims = evaluateClaims(mpc, rmpf, th);
  ASSERT_EQ(claims.size(), 2u);
  EXPECT_EQ(claims[0].id, "link_tracks_under_switched_disturbance");
  EXPECT_EQ(claims[1].id, "pitch_damping");
  EXPECT_TRUE(claims[0].reproduced);
  EXPECT_TRUE(claims[1].reproduced);
  rmpf.link_rmse_after_switch = 0.06;
  rmpf.pitch.overshoot = 0.03;  // RMPF leads by more than the band: not critically damped
  claims = evaluateClaims(mpc, rmpf, th);
  EXPECT_FALSE(claims[0].reproduced);
  EXPECT_FALSE(claims[1].reproduced);
  rmpf.pitch.overshoot = 0.0;
  mpc.pitch.reversals = 0;
  mpc.pitch.overshoot = 0.02;  // not beyond the band: MPC shows no underdamping
  EXPECT_FALSE(evaluateClaims(mpc, rmpf, th)[1].reproduced);
  mpc.pitch.overshoot = 0.021;
  EXPECT_TRUE(evaluateClaims(mpc, rmpf, th)[1].reproduced);
  EXPECT_FALSE(claims[0].text.empty());
  EXPECT_NE(claims[0].criterion.find("0.05"), std::string::npos);
}

}  // namespace
}  // namespace uvms::sim
