#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <uvms/app/config.hpp>

namespace uvms::config {
namespace {

const std::string kPaper = std::string(UVMS_SOURCE_DIR) + "/config/paper.json";

nlohmann::json paperJson() {
  std::ifstream in(kPaper);
  return nlohmann::json::parse(in);
}

// Parses a mutated paper file and returns the error message ("" if it parsed).
std::string errorOf(const nlohmann::json& j) {
  try {
    (void)parseScenario(j.dump(), "test.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, PaperFileParses) {
  const sim::Scenario s = loadScenarioFile(kPaper);
  EXPECT_EQ(s.name, "paper_fig6");
  EXPECT_EQ(s.steps(), 20000);
  EXPECT_DOUBLE_EQ(s.dt, 0.001);
  EXPECT_EQ(s.disturbances.size(), 5u);
  EXPECT_EQ(s.disturbances[4].shape, sim::DisturbanceShape::kSquare);
  EXPECT_DOUBLE_EQ(s.disturbances[4].frequency, 0.25);
  EXPECT_DOUBLE_EQ(s.disturbances[3].duration, 10.0);
  EXPECT_DOUBLE_EQ(s.plant.link_mass_amplitude, 10.0);
  EXPECT_TRUE(s.plant_options.mass_variation);
  EXPECT_DOUBLE_EQ(s.controller.nominal.params.link_mass, 20.0);
  EXPECT_EQ(s.controller.fuzzy.scale_mode, fuzzy::ScaleMode::kEstimateMagnitude);
  EXPECT_DOUBLE_EQ(s.blend_time, 0.5);
  EXPECT_DOUBLE_EQ(s.link_switch_time, 10.0);
  EXPECT_DOUBLE_EQ(s.claims.c1_mpc_link_rmse_min, 0.10);
}

// The paper scenario names its estimator by a bandwidth ("auto": a decade above the fastest
// perturbation it declares, docs/control.md §4); a number or per-axis gains parse too.
TEST(Config, PaperEstimatorIsChosenFromItsDeclaredContent) {
  const sim::Scenario s = loadScenarioFile(kPaper);
  const sim::EstimatorDesign& d = s.estimator_design;
  EXPECT_EQ(d.source, sim::EstimatorDesign::Source::kAuto);
  EXPECT_NEAR(d.perturbation_frequency, 2.0, 1e-12);  // the 5 sin(2t) pitch and link terms
  // A decade above would be 20 rad/s; a 20 ms delay margin (the command timeout) allows less.
  EXPECT_LT(d.delay_limit, 20.0);
  EXPECT_DOUBLE_EQ(d.bandwidth, d.delay_limit);
  EXPECT_NEAR(d.delay_margin, s.safety.command_timeout, 1e-6);
  EXPECT_GT(d.rule_limit, d.bandwidth);
  EXPECT_GT(d.stable_limit, d.rule_limit);
  EXPECT_EQ(s.controller.estimator.form, estimator::Form::kAcceleration);
  EXPECT_TRUE(s.controller.estimator.free_response);
  EXPECT_EQ(s.safety.actuator_limit, plant::Vec4(400.0, 400.0, 600.0, 200.0));

  nlohmann::json j = paperJson();
  j["controller"]["estimator"]["bandwidth"] = 5.0;
  const sim::Scenario five = parseScenario(j.dump(), "test.json");
  EXPECT_EQ(five.estimator_design.source, sim::EstimatorDesign::Source::kBandwidth);
  EXPECT_DOUBLE_EQ(five.estimator_design.bandwidth, 5.0);
  EXPECT_LT(five.controller.estimator.gain[0], s.controller.estimator.gain[0]);
  j["controller"]["estimator"].erase("bandwidth");
  j["controller"]["estimator"]["gain"] = {50, 60, 70, 80};
  const sim::Scenario gains = parseScenario(j.dump(), "test.json");
  EXPECT_EQ(gains.controller.estimator.gain, plant::Vec4(50, 60, 70, 80));
  EXPECT_EQ(gains.estimator_design.source, sim::EstimatorDesign::Source::kGain);
  // With a 5 ms command timeout and a 10 ms period the sampling rule is what caps it.
  j = paperJson();
  j["dt"] = 0.01;
  j["safety"]["command_timeout"] = 0.005;
  const sim::Scenario coarse = parseScenario(j.dump(), "test.json");
  EXPECT_LT(coarse.estimator_design.rule_limit, coarse.estimator_design.delay_limit);
  EXPECT_DOUBLE_EQ(coarse.estimator_design.bandwidth, coarse.estimator_design.rule_limit);
  // A longer timeout asks for a slower estimator.
  j = paperJson();
  j["safety"]["command_timeout"] = 0.1;
  EXPECT_LT(parseScenario(j.dump(), "test.json").estimator_design.bandwidth, d.bandwidth);
}

TEST(Config, OneLineErrorsNameTheKey) {
  struct Case {
    const char* what;
    std::function<void(nlohmann::json&)> mutate;
    const char* expected;
  };
  const Case cases[] = {
      {"negative mass", [](auto& j) { j["plant"]["link_mass"] = -3; },
       "test.json: plant.link_mass: must be a number > 0 (got -3)"},
      {"wrong type", [](auto& j) { j["duration"] = "twenty"; }, "test.json: duration: must be a number"},
      {"negative dt", [](auto& j) { j["dt"] = -0.001; }, "test.json: dt: must be a number > 0"},
      {"unknown key", [](auto& j) { j["controller"]["estimator"]["gamma"] = 50; },
       "test.json: controller.estimator.gamma: unknown key"},
      {"missing key", [](auto& j) { j["reference"].erase("pitch"); },
       "test.json: reference.pitch: missing required key"},
      {"NaN string", [](auto& j) { j["disturbances"][0]["amplitude"] = "NaN"; },
       "test.json: disturbances[0].amplitude: must be a number"},
      {"vector size", [](auto& j) { j["plant"]["drag"] = {1, 2, 3}; },
       "test.json: plant.drag: must be an array of 4 numbers"},
      {"vector element", [](auto& j) { j["controller"]["fuzzy"]["e_range"][2] = 0; },
       "test.json: controller.fuzzy.e_range[2]: must be a number > 0 (got 0)"},
      {"bad axis", [](auto& j) { j["disturbances"][1]["axis"] = "yaw"; },
       "test.json: disturbances[1].axis: must be one of x, z, pitch, link"},
      {"bad shape", [](auto& j) { j["disturbances"][1]["shape"] = "tri"; },
       "test.json: disturbances[1].shape: must be one of"},
      {"zero duration", [](auto& j) { j["disturbances"][3]["duration"] = 0; },
       "test.json: disturbances[3].duration: must be a number > 0"},
      {"sine without frequency", [](auto& j) { j["disturbances"][0].erase("frequency"); },
       "test.json: disturbances[0].frequency: must be a finite number > 0"},
      {"duplicate id", [](auto& j) { j["disturbances"][1]["id"] = "x_sine"; },
       "test.json: disturbances[1].id: must be unique"},
      {"bad mode", [](auto& j) { j["mode_plan"][0]["mode"] = "pid"; },
       "test.json: mode_plan[0].mode: must be mpc or rmpf"},
      {"bad bool", [](auto& j) { j["plant"]["options"]["drag"] = 1; },
       "test.json: plant.options.drag: must be true or false"},
      {"bad rule term", [](auto& j) { j["controller"]["fuzzy"]["rules"] = "mine"; },
       "test.json: controller.fuzzy.rules: must be \"paper\""},
      {"bandwidth past the sampling rule",
       [](auto& j) { j["controller"]["estimator"]["bandwidth"] = 60; },
       "test.json: controller.estimator.bandwidth: must be at most 48.18 rad/s at dt = 0.001 s"},
      {"bandwidth inside the jump", [](auto& j) { j["controller"]["estimator"]["bandwidth"] = 1.0; },
       "test.json: controller.estimator.bandwidth: no estimator gain gives a bandwidth of 1 rad/s: "
       "it jumps from 0.5"},
      {"bandwidth not a number", [](auto& j) { j["controller"]["estimator"]["bandwidth"] = "fast"; },
       "test.json: controller.estimator.bandwidth: must be a number"},
      {"negative bandwidth", [](auto& j) { j["controller"]["estimator"]["bandwidth"] = -1; },
       "test.json: controller.estimator.bandwidth: must be a number > 0 [rad/s] or \"auto\""},
      {"bandwidth and gain",
       [](auto& j) {
         j["controller"]["estimator"]["bandwidth"] = 5;
         j["controller"]["estimator"]["gain"] = {1, 1, 1, 1};
       },
       "test.json: controller.estimator.gain: give either bandwidth or gain, not both"},
      {"bad form", [](auto& j) { j["controller"]["estimator"]["form"] = "force"; },
       "test.json: controller.estimator.form: must be acceleration or paper"},
      {"the former xi key", [](auto& j) { j["controller"]["estimator"]["xi"] = {1, 1, 1, 1}; },
       "test.json: controller.estimator.xi: unknown key"},
      {"bad chirp", [](auto& j) {
         j["disturbances"][0]["shape"] = "chirp";
         j["disturbances"][0].erase("duration");
       },
       "test.json: disturbances[0].duration: must be finite for chirp"},
      {"old c2 threshold", [](auto& j) { j["claims"]["c2_rmpf_peak_ratio_max"] = 0.02; },
       "test.json: claims.c2_rmpf_peak_ratio_max: unknown key"},
      {"band out of range", [](auto& j) { j["claims"]["c2_band"] = 1.5; },
       "test.json: claims.c2_band: must be a number > 0 and < 1"},
      {"zero actuator limit", [](auto& j) { j["safety"]["actuator_limit"] = {100, 100, 0, 100}; },
       "test.json: safety.actuator_limit[2]: must be a number > 0"},
      {"short disturbance limit", [](auto& j) { j["safety"]["disturbance_limit"] = {1, 2}; },
       "test.json: safety.disturbance_limit: must be an array of 4 numbers"},
      {"zero command timeout", [](auto& j) { j["safety"]["command_timeout"] = 0; },
       "test.json: safety.command_timeout: must be a number > 0 and <= 10 [s] (got 0)"},
      {"negative hold gain", [](auto& j) { j["safety"]["hold_kd"] = {1, 1, 1, -1}; },
       "test.json: safety.hold_kd[3]: must be a number >= 0"},
      {"unknown safety key", [](auto& j) { j["safety"]["timeout"] = 1; },
       "test.json: safety.timeout: unknown key"},
  };
  for (const auto& c : cases) {
    nlohmann::json j = paperJson();
    c.mutate(j);
    const std::string err = errorOf(j);
    EXPECT_EQ(err.rfind(c.expected, 0), 0u) << c.what << ": got \"" << err << "\"";
    EXPECT_EQ(err.find('\n'), std::string::npos) << c.what;
  }
}

TEST(Config, InvalidJsonAndMissingFile) {
  try {
    (void)parseScenario("{\"name\": ", "broken.json");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("broken.json: invalid JSON", 0), 0u) << e.what();
  }
  EXPECT_THROW((void)loadScenarioFile("/nonexistent/paper.json"), ConfigError);
}

TEST(Config, OptionalKeysTakeDefaults) {
  const std::string text = R"({"name": "min", "duration": 1, "dt": 0.01,
    "reference": {"x": {"kind": "constant"}, "z": {"kind": "constant"},
                  "pitch": {"kind": "constant"}, "link": {"kind": "constant", "offset": 0.5}}})";
  const sim::Scenario s = parseScenario(text, "min.json");
  EXPECT_EQ(s.steps(), 100);
  EXPECT_TRUE(s.disturbances.empty());
  EXPECT_DOUBLE_EQ(s.reference.axes[3].offset, 0.5);
  EXPECT_DOUBLE_EQ(s.plant.link_mass, plant::Params().link_mass);
  EXPECT_DOUBLE_EQ(s.controller.prediction_time, 1.0);
  ASSERT_EQ(s.mode_plan.switches.size(), 1u);
  EXPECT_EQ(s.mode_plan.switches[0].mode, sim::Mode::kRmpf);
  EXPECT_EQ(s.safety.actuator_limit, sim::SafetyConfig().actuator_limit);
  EXPECT_DOUBLE_EQ(s.safety.command_timeout, sim::SafetyConfig().command_timeout);
}

TEST(Config, SafetySectionIsRead) {
  nlohmann::json j = paperJson();
  j["safety"] = {{"actuator_limit", {500, 600, 70, 80}},
                 {"disturbance_limit", {50, 60, 7, 8}},
                 {"command_timeout", 0.015},
                 {"hold_kp", {1, 2, 3, 4}},
                 {"hold_kd", {5, 6, 7, 8}}};
  const sim::Scenario s = parseScenario(j.dump(), "test.json");
  EXPECT_EQ(s.safety.actuator_limit, plant::Vec4(500, 600, 70, 80));
  EXPECT_EQ(s.safety.disturbance_limit, plant::Vec4(50, 60, 7, 8));
  EXPECT_DOUBLE_EQ(s.safety.command_timeout, 0.015);
  EXPECT_EQ(s.safety.hold_kp, plant::Vec4(1, 2, 3, 4));
  EXPECT_EQ(s.safety.hold_kd, plant::Vec4(5, 6, 7, 8));
}

// The estimator's clamp never lets a compensation exceed what mpc accepts (twice the
// actuator plus disturbance limit): a larger configured limit is cut to their sum.
TEST(Config, EstimatorLimitIsCutToActuatorPlusDisturbanceLimit) {
  nlohmann::json j = paperJson();
  j["safety"] = {{"actuator_limit", {500, 600, 70, 80}}, {"disturbance_limit", {50, 60, 7, 8}}};
  j["controller"]["estimator"]["limit"] = {10000, 100, 10000, 1};
  const sim::Scenario s = parseScenario(j.dump(), "test.json");
  EXPECT_EQ(s.controller.estimator.limit, plant::Vec4(550, 100, 77, 1));
}

}  // namespace
}  // namespace uvms::config
