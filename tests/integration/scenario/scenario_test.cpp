#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/sim/paper.hpp>

namespace uvms::sim {
namespace {

const std::string kPaper = std::string(UVMS_SOURCE_DIR) + "/config/paper.json";

class Recorder final : public SampleSink {
 public:
  void consume(const Sample& s) override { samples.push_back(s); }
  std::vector<Sample> samples;
};

bool allFinite(const Sample& s) {
  return std::isfinite(s.t) && std::isfinite(s.weight) && s.q.allFinite() && s.qd.allFinite() &&
         s.tau.allFinite() && s.tau_mpc.allFinite() && s.delta_est.allFinite() &&
         s.rho.allFinite() && s.u_fuzzy.allFinite() && s.disturbance.allFinite();
}

bool bitwiseEqual(const Vec4& a, const Vec4& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * 4) == 0;
}

TEST(PaperScenario, BothControllersRunToTheEndFinite) {
  const Scenario s = config::loadScenarioFile(kPaper);
  for (Mode mode : {Mode::kMpc, Mode::kRmpf}) {
    Recorder rec;
    const RunResult r = runInProcess(s, ModePlan::constant(mode), rec);
    EXPECT_TRUE(r.finite) << modeName(mode);
    ASSERT_EQ(rec.samples.size(), 20000u) << modeName(mode);
    EXPECT_TRUE(r.final_state.q.allFinite());
    for (const Sample& x : rec.samples) ASSERT_TRUE(allFinite(x)) << modeName(mode) << " step " << x.step;
    EXPECT_EQ(rec.samples.back().step, 19999);
    EXPECT_DOUBLE_EQ(rec.samples.back().t, 19999 * s.dt);
    // MPC applies no compensation; RMPF applies all of it.
    const Sample& mid = rec.samples[5000];
    if (mode == Mode::kMpc) {
      EXPECT_EQ(mid.weight, 0.0);
      EXPECT_TRUE(bitwiseEqual(mid.tau, mid.tau_mpc));
    } else {
      EXPECT_EQ(mid.weight, 1.0);
      EXPECT_FALSE(bitwiseEqual(mid.tau, mid.tau_mpc));
    }
  }
}

TEST(PaperScenario, TwoRunsAreBitwiseIdentical) {
  const Scenario s = config::loadScenarioFile(kPaper);
  Recorder a, b;
  runInProcess(s, ModePlan::constant(Mode::kRmpf), a);
  runInProcess(s, ModePlan::constant(Mode::kRmpf), b);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    const Sample& x = a.samples[k];
    const Sample& y = b.samples[k];
    ASSERT_TRUE(bitwiseEqual(x.q, y.q) && bitwiseEqual(x.qd, y.qd) && bitwiseEqual(x.tau, y.tau) &&
                bitwiseEqual(x.delta_est, y.delta_est) && bitwiseEqual(x.rho, y.rho) &&
                bitwiseEqual(x.disturbance, y.disturbance))
        << "step " << k;
  }
}

TEST(PaperScenario, DisturbancesFollowTheReconstruction) {
  const Scenario s = config::loadScenarioFile(kPaper);
  DisturbanceSchedule d;
  ASSERT_TRUE(s.buildSchedule(d).empty());
  for (double t : {0.3, 4.1, 9.9}) {
    const Vec4 v = d.at(t);
    EXPECT_NEAR(v[plant::kX], 10.0 * std::sin(t), 1e-9);
    EXPECT_NEAR(v[plant::kZ], 10.0 * std::cos(t), 1e-9);
    EXPECT_NEAR(v[plant::kPitch], 5.0 * std::sin(2.0 * t), 1e-9);
    EXPECT_NEAR(v[plant::kLink], 5.0 * std::sin(2.0 * t), 1e-9);
  }
  EXPECT_EQ(d.at(10.5)[plant::kLink], 10.0);
  EXPECT_EQ(d.at(12.5)[plant::kLink], -10.0);
  EXPECT_EQ(d.at(14.5)[plant::kLink], 10.0);
}

TEST(ModePlan, MpcToRmpfAtTenSecondsRampsTheWeight) {
  Scenario s = config::loadScenarioFile(kPaper);
  s.duration = 11.0;
  const ModePlan plan{{ModeSwitch{0.0, Mode::kMpc}, ModeSwitch{10.0, Mode::kRmpf}}};
  Recorder rec;
  runInProcess(s, plan, rec);
  ASSERT_EQ(rec.samples.size(), 11000u);
  const long k0 = 10000;                                  // round(10 / dt)
  const long blend = std::lround(s.blend_time / s.dt);    // 500 steps
  for (long k = 0; k < k0; ++k) {
    ASSERT_EQ(rec.samples[k].weight, 0.0) << k;
    ASSERT_EQ(rec.samples[k].mode, Mode::kMpc) << k;
  }
  for (long k = k0; k <= k0 + blend; ++k) {
    const double expected = static_cast<double>(k - k0) / static_cast<double>(blend);
    ASSERT_NEAR(rec.samples[k].weight, expected, 1e-12) << k;
    ASSERT_EQ(rec.samples[k].mode, Mode::kRmpf) << k;
  }
  for (long k = k0 + blend; k < 11000; ++k) ASSERT_EQ(rec.samples[k].weight, 1.0) << k;
  // The applied command is tau_MPC minus the weighted compensation.
  const Sample& half = rec.samples[k0 + blend / 2];
  const Vec4 comp = half.delta_est + half.u_fuzzy;
  EXPECT_LT((half.tau - (half.tau_mpc - 0.5 * comp)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(PaperScenario, SummaryHasEveryRequiredKey) {
  Scenario s = config::loadScenarioFile(kPaper);
  s.duration = 2.0;  // the structure, not the figures
  PaperReport report;
  report.comparison = runComparison(s);
  report.ablation = runAblation(s);
  report.has_sweep = true;
  report.sweep = runBandwidthSweep(s, 0.3, 3);
  const auto cases = robustnessCases(s);
  report.robustness = runRobustness({cases.front(), cases.back()});
  MonteCarloSpec mc;
  mc.profiles = 3;
  report.monte_carlo.push_back(runMonteCarlo(s, mc));
  const nlohmann::json j = io::summaryJson(s, report);
  for (const char* k : {"scenario", "dt", "duration", "estimator", "actuator_limit", "runs",
                        "comparison", "claims", "ablation", "sweep", "robustness", "monte_carlo"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* run : {"mpc", "rmpf"}) {
    const auto& m = j.at("runs").at(run);
    EXPECT_TRUE(m.contains("link_rmse_after_switch"));
    for (const char* key : {"travel", "band", "overshoot", "reversals"})
      EXPECT_TRUE(m.at("pitch").at(key).is_number()) << key;
    for (const char* axis : {"x", "z", "pitch", "link"}) {
      for (const char* key : {"rmse", "iae", "itae", "max_abs_error", "overshoot", "energy",
                              "total_variation", "peak_command", "saturated_time"}) {
        ASSERT_TRUE(m.at("axes").at(axis).contains(key)) << run << " " << axis << " " << key;
        EXPECT_TRUE(m.at("axes").at(axis).at(key).is_number());
      }
      const auto& zeta = m.at("axes").at(axis).at("damping_ratio");
      EXPECT_TRUE(zeta.is_number() || zeta.is_null());
    }
  }
  ASSERT_EQ(j.at("claims").size(), 2u);
  for (const auto& c : j.at("claims"))
    for (const char* key : {"id", "text", "reproduced", "criterion", "numbers"})
      EXPECT_TRUE(c.contains(key)) << key;
  ASSERT_EQ(j.at("ablation").size(), 4u);
  ASSERT_EQ(j.at("sweep").at("points").size(), 3u);
  ASSERT_EQ(j.at("robustness").size(), 2u);
  for (const auto& v : j.at("robustness"))
    for (const char* key : {"group", "name", "claims", "mpc", "rmpf", "comparison"})
      EXPECT_TRUE(v.contains(key)) << key;
  EXPECT_EQ(j.at("monte_carlo").at(0).at("profiles"), 3);
  // The x0.5 disturbance case is its own scenario, not the base.
  EXPECT_NE(report.robustness[0].result.rmpf.axes[0].rmse, report.comparison.rmpf.axes[0].rmse);
}

// The ablation (issue: what the estimator and the fuzzy term each contribute): its MPC and
// RMPF entries are the comparison's runs, bit for bit; the estimator-only entry differs from
// RMPF only by the fuzzy term, the printed-paper entry by the estimator's form and options.
TEST(PaperScenario, AblationSeparatesEstimatorAndFuzzyContributions) {
  const Scenario s = config::loadScenarioFile(kPaper);
  const ComparisonResult c = runComparison(s);
  const std::vector<AblationEntry> a = runAblation(s);
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(a[0].name, "mpc");
  EXPECT_EQ(a[1].name, "mpc_estimator");
  EXPECT_EQ(a[2].name, "rmpf_paper");
  EXPECT_EQ(a[3].name, "rmpf");
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(a[0].outcome.metrics.axes[i].rmse, c.mpc.axes[i].rmse);
    EXPECT_EQ(a[3].outcome.metrics.axes[i].rmse, c.rmpf.axes[i].rmse);
  }
  EXPECT_TRUE(a[1].outcome.finite && a[3].outcome.finite);
  const Scenario est = ablationScenario(s, "mpc_estimator");
  EXPECT_EQ(est.controller.fuzzy.scale_mode, fuzzy::ScaleMode::kFixed);
  EXPECT_EQ(est.controller.fuzzy.gain, Vec4::Zero());
  EXPECT_EQ(est.controller.estimator.gain, s.controller.estimator.gain);
  // No fuzzy term in that run: u_fuzzy is zero at every step.
  Recorder rec;
  runInProcess(est, ModePlan::constant(Mode::kRmpf), rec);
  for (const Sample& x : rec.samples) ASSERT_EQ(x.u_fuzzy, Vec4::Zero()) << x.step;
  EXPECT_NE(a[1].outcome.metrics.axes[plant::kLink].rmse, a[3].outcome.metrics.axes[plant::kLink].rmse);
  const Scenario paper = ablationScenario(s, "rmpf_paper");
  EXPECT_EQ(paper.controller.estimator.form, estimator::Form::kPaper);
  EXPECT_FALSE(paper.controller.estimator.shadow_error);
  EXPECT_FALSE(paper.controller.estimator.free_response);
  EXPECT_EQ(paper.controller.fuzzy.scale_mode, fuzzy::ScaleMode::kEstimate);
}

// Actuator limits (issue item 3): the in-process plant applies the command saturated to the
// scenario's limits, as the plant service does, and both controllers obey them.
TEST(PaperScenario, ThePlantAppliesTheCommandSaturatedToTheActuatorLimits) {
  Scenario s = config::loadScenarioFile(kPaper);
  s.duration = 3.0;
  for (Mode mode : {Mode::kMpc, Mode::kRmpf}) {
    Recorder rec;
    runInProcess(s, ModePlan::constant(mode), rec);
    long saturated = 0;
    for (const Sample& x : rec.samples) {
      ASSERT_EQ(x.tau_applied, saturate(x.tau, s.safety.actuator_limit)) << x.step;
      ASSERT_TRUE((x.tau_applied.cwiseAbs().array() <= s.safety.actuator_limit.array()).all());
      if (x.tau_applied != x.tau) ++saturated;
    }
    // The 1 m heave error at t = 0 asks for more than 400 N: the limit binds at start-up.
    EXPECT_GT(saturated, 0) << modeName(mode);
  }
}

}  // namespace
}  // namespace uvms::sim
