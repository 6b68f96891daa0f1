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
  const Scenario s = config::loadScenarioFile(kPaper);
  const ComparisonResult r = runComparison(s);
  const auto rob = runRobustness(s, standardRobustnessVariants());
  const nlohmann::json j = io::summaryJson(s, r, rob);
  for (const char* k : {"scenario", "dt", "duration", "runs", "claims", "robustness"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* run : {"mpc", "rmpf"}) {
    const auto& m = j.at("runs").at(run);
    EXPECT_TRUE(m.contains("link_rmse_after_switch"));
    EXPECT_TRUE(m.contains("pitch_peak_ratio"));
    for (const char* axis : {"x", "z", "pitch", "link"})
      for (const char* key : {"rmse", "iae", "itae", "max_abs_error", "overshoot", "energy",
                              "total_variation"}) {
        ASSERT_TRUE(m.at("axes").at(axis).contains(key)) << run << " " << axis << " " << key;
        EXPECT_TRUE(m.at("axes").at(axis).at(key).is_number());
      }
  }
  ASSERT_EQ(j.at("claims").size(), 2u);
  for (const auto& c : j.at("claims"))
    for (const char* key : {"id", "text", "reproduced", "criterion", "numbers"})
      EXPECT_TRUE(c.contains(key)) << key;
  ASSERT_EQ(j.at("robustness").size(), 5u);
  for (const auto& v : j.at("robustness"))
    for (const char* key : {"variant", "disturbance_scale", "nominal_scale", "claims", "mpc", "rmpf"})
      EXPECT_TRUE(v.contains(key)) << key;
  // The x1 variant is the base scenario: same numbers.
  EXPECT_EQ(rob[1].result.rmpf.link_rmse_after_switch, r.rmpf.link_rmse_after_switch);
}

}  // namespace
}  // namespace uvms::sim
