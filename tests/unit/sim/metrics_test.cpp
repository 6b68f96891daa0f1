#include <gtest/gtest.h>

#include <cmath>

#include <uvms/sim/metrics.hpp>

namespace uvms::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 0.01;

template <typename F>
RunMetrics run(long n, F fill, double link_switch = 10.0, double pitch_window = 10.0) {
  MetricsAccumulator acc(kDt, link_switch, pitch_window);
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

TEST(Metrics, EnergyAndTotalVariation) {
  const long n = 500;
  const RunMetrics m = run(n, [](Sample& s) {
    s.tau = Vec4::Constant(3.0);
    s.tau[1] = (s.step % 2 == 0) ? 1.0 : -1.0;  // alternates: |jump| = 2 each step
  });
  EXPECT_NEAR(m.axes[0].energy, 9.0 * n * kDt, 1e-9);
  EXPECT_EQ(m.axes[0].total_variation, 0.0);
  EXPECT_NEAR(m.axes[1].energy, 1.0 * n * kDt, 1e-9);
  EXPECT_NEAR(m.axes[1].total_variation, 2.0 * (n - 1), 1e-9);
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

TEST(Metrics, PitchPeakRatioOfAnUnderdampedError) {
  // First lobe negative, peak -1 at t = 1; second lobe +0.3 at t = 3; a third lobe of the
  // first lobe's sign (-0.5) is not an opposite-sign extremum; +0.9 after the window is out.
  const RunMetrics m = run(1200, [](Sample& s) {
    const double t = s.t;
    double e = 0.0;
    if (t <= 2.0)
      e = -std::sin(kPi * t / 2.0);
    else if (t <= 4.0)
      e = 0.3 * std::sin(kPi * (t - 2.0) / 2.0);
    else if (t <= 6.0)
      e = -0.5 * std::sin(kPi * (t - 4.0) / 2.0);
    else if (t > 10.5)
      e = 0.9;  // after the 10 s window: ignored
    s.q_d[plant::kPitch] = 1.0;
    s.q[plant::kPitch] = 1.0 + e;
  });
  EXPECT_NEAR(m.pitch_peak_ratio, 0.3, 1e-9);
  EXPECT_NEAR(m.pitch_first_peak, -1.0, 1e-9);
  EXPECT_NEAR(m.pitch_second_peak, 0.3, 1e-9);
}

TEST(Metrics, PitchPeakRatioZeroWithoutCrossing) {
  const RunMetrics m = run(1000, [](Sample& s) {
    s.q_d[plant::kPitch] = kPi * (1.0 - std::exp(-s.t / 2.0));
    s.q[plant::kPitch] = s.q_d[plant::kPitch] - 0.2 * (1.0 - std::exp(-s.t));
  });
  EXPECT_EQ(m.pitch_peak_ratio, 0.0);
  EXPECT_LT(m.pitch_first_peak, -0.1);
}

TEST(Claims, VerdictsFollowThresholds) {
  RunMetrics mpc, rmpf;
  mpc.link_rmse_after_switch = 0.3;
  rmpf.link_rmse_after_switch = 0.01;
  mpc.pitch_peak_ratio = 0.2;
  rmpf.pitch_peak_ratio = 0.0;
  const ClaimThresholds th;
  auto claims = evaluateClaims(mpc, rmpf, th);
  ASSERT_EQ(claims.size(), 2u);
  EXPECT_EQ(claims[0].id, "link_tracks_under_switched_disturbance");
  EXPECT_EQ(claims[1].id, "pitch_damping");
  EXPECT_TRUE(claims[0].reproduced);
  EXPECT_TRUE(claims[1].reproduced);
  rmpf.link_rmse_after_switch = 0.06;
  mpc.pitch_peak_ratio = 0.02;  // not strictly above: MPC counts as not underdamped
  claims = evaluateClaims(mpc, rmpf, th);
  EXPECT_FALSE(claims[0].reproduced);
  EXPECT_FALSE(claims[1].reproduced);
  EXPECT_FALSE(claims[0].text.empty());
  EXPECT_NE(claims[0].criterion.find("0.05"), std::string::npos);
}

}  // namespace
}  // namespace uvms::sim
