#include <uvms/app/config.hpp>
#include <uvms/sim/estimator_choice.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <sstream>

#include <Eigen/Cholesky>
#include <nlohmann/json.hpp>

namespace uvms::config {

namespace {

using nlohmann::json;
using Pred = std::function<bool(double)>;
using plant::Mat4;

const Pred kAny = [](double) { return true; };
const Pred kPositive = [](double v) { return v > 0.0; };
const Pred kNonNegative = [](double v) { return v >= 0.0; };

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string shortDump(const json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

// Reads one scenario document; every accessor records which keys an object used so
// unknown keys can be rejected.
class Parser {
 public:
  explicit Parser(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw ConfigError(source_ + ": " + (path.empty() ? "(top level)" : path) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& path, const std::string& what, const json& got) const {
    fail(path, what + " (got " + shortDump(got) + ")");
  }

  // Checks j is an object holding only `allowed` keys and every `required` key.
  void object(const json& j, const std::string& path, std::initializer_list<const char*> allowed,
              std::initializer_list<const char*> required = {}) const {
    if (!j.is_object()) fail(path, "must be an object", j);
    for (auto it = j.begin(); it != j.end(); ++it) {
      bool known = false;
      for (const char* a : allowed) known = known || it.key() == a;
      if (!known) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(join(path, it.key()), "unknown key (allowed here: " + list + ")");
      }
    }
    for (const char* r : required)
      if (!j.contains(r)) fail(join(path, r), "missing required key");
  }

  double number(const json& j, const std::string& path, const Pred& ok,
                const std::string& allowed) const {
    if (!j.is_number()) fail(path, "must be a number" + allowed, j);
    const double v = j.get<double>();
    if (!std::isfinite(v) || !ok(v)) fail(path, "must be a number" + allowed, j);
    return v;
  }
  double number(const json& obj, const std::string& path, const char* key, double def,
                const Pred& ok = kAny, const std::string& allowed = "") const {
    if (!obj.contains(key)) return def;
    return number(obj.at(key), join(path, key), ok, allowed);
  }
  double required(const json& obj, const std::string& path, const char* key, const Pred& ok,
                  const std::string& allowed) const {
    if (!obj.contains(key)) fail(join(path, key), "missing required key");
    return number(obj.at(key), join(path, key), ok, allowed);
  }

  Vec4 vec4(const json& obj, const std::string& path, const char* key, const Vec4& def,
            const Pred& ok = kAny, const std::string& allowed = "") const {
    if (!obj.contains(key)) return def;
    const json& j = obj.at(key);
    const std::string p = join(path, key);
    if (!j.is_array() || j.size() != 4)
      fail(p, "must be an array of 4 numbers [x, z, pitch, link]", j);
    Vec4 v;
    for (int i = 0; i < 4; ++i)
      v[i] = number(j[static_cast<std::size_t>(i)], p + "[" + std::to_string(i) + "]", ok, allowed);
    return v;
  }

  bool boolean(const json& obj, const std::string& path, const char* key, bool def) const {
    if (!obj.contains(key)) return def;
    const json& j = obj.at(key);
    if (!j.is_boolean()) fail(join(path, key), "must be true or false", j);
    return j.get<bool>();
  }

  std::string string(const json& obj, const std::string& path, const char* key,
                     const std::string& def, bool is_required = false) const {
    if (!obj.contains(key)) {
      if (is_required) fail(join(path, key), "missing required key");
      return def;
    }
    const json& j = obj.at(key);
    if (!j.is_string()) fail(join(path, key), "must be a string", j);
    return j.get<std::string>();
  }

  const json& child(const json& obj, const char* key) const {
    static const json empty = json::object();
    return obj.contains(key) ? obj.at(key) : empty;
  }

  plant::Params params(const json& j, const std::string& path,
                       std::initializer_list<const char*> extra_keys) const {
    std::vector<const char*> keys = {"vehicle_mass", "vehicle_radius", "vehicle_inertia",
                                     "vehicle_displaced_mass", "link_mass", "link_mass_amplitude",
                                     "link_mass_frequency", "link_length", "link_displaced_mass",
                                     "added_mass", "drag", "gravity"};
    keys.insert(keys.end(), extra_keys.begin(), extra_keys.end());
    if (!j.is_object()) fail(path, "must be an object", j);
    for (auto it = j.begin(); it != j.end(); ++it) {
      bool known = false;
      for (const char* k : keys) known = known || it.key() == k;
      if (!known) {
        std::string list;
        for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        fail(join(path, it.key()), "unknown key (allowed here: " + list + ")");
      }
    }
    const plant::Params d;
    plant::Params p;
    const std::string gt0 = " > 0", ge0 = " >= 0";
    p.vehicle_mass = number(j, path, "vehicle_mass", d.vehicle_mass, kPositive, gt0);
    p.vehicle_radius = number(j, path, "vehicle_radius", d.vehicle_radius, kPositive, gt0);
    p.vehicle_inertia = number(j, path, "vehicle_inertia", d.vehicle_inertia, kPositive, gt0);
    p.vehicle_displaced_mass =
        number(j, path, "vehicle_displaced_mass", d.vehicle_displaced_mass, kNonNegative, ge0);
    p.link_mass = number(j, path, "link_mass", d.link_mass, kPositive, gt0);
    const double m0 = p.link_mass;
    p.link_mass_amplitude =
        number(j, path, "link_mass_amplitude", d.link_mass_amplitude,
               [m0](double v) { return v >= 0.0 && v < m0; }, " >= 0 and < link_mass");
    p.link_mass_frequency =
        number(j, path, "link_mass_frequency", d.link_mass_frequency, kNonNegative, ge0);
    p.link_length = number(j, path, "link_length", d.link_length, kPositive, gt0);
    p.link_displaced_mass =
        number(j, path, "link_displaced_mass", d.link_displaced_mass, kNonNegative, ge0);
    p.added_mass = vec4(j, path, "added_mass", d.added_mass, kNonNegative, ge0);
    p.drag = vec4(j, path, "drag", d.drag, kNonNegative, ge0);
    p.gravity = number(j, path, "gravity", d.gravity, kNonNegative, ge0);
    return p;
  }

  sim::AxisReference axisReference(const json& j, const std::string& path) const {
    object(j, path, {"kind", "amplitude", "omega", "phase", "offset", "time_constant"}, {"kind"});
    sim::AxisReference a;
    const std::string kind = string(j, path, "kind", "", true);
    if (!sim::parseReferenceKind(kind, a.kind))
      fail(join(path, "kind"), "must be one of constant, sine, cosine, exp_rise", j.at("kind"));
    a.amplitude = number(j, path, "amplitude", 0.0);
    a.omega = number(j, path, "omega", 0.0);
    a.phase = number(j, path, "phase", 0.0);
    a.offset = number(j, path, "offset", 0.0);
    a.time_constant = number(j, path, "time_constant", 1.0, kPositive, " > 0");
    return a;
  }

  sim::DisturbanceSpec disturbance(const json& j, const std::string& path) const {
    object(j, path,
           {"id", "axis", "shape", "amplitude", "frequency", "frequency_end", "period", "phase",
            "offset", "start", "duration", "pulse_width", "seed", "sample_rate", "description"},
           {"id", "axis", "shape"});
    sim::DisturbanceSpec d;
    d.id = string(j, path, "id", "", true);
    if (d.id.empty()) fail(join(path, "id"), "must be a non-empty string", j.at("id"));
    (void)string(j, path, "description", "");
    if (!sim::parseAxis(string(j, path, "axis", "", true), d.axis))
      fail(join(path, "axis"), "must be one of x, z, pitch, link", j.at("axis"));
    if (!sim::parseShape(string(j, path, "shape", "", true), d.shape))
      fail(join(path, "shape"), "must be one of step, sine, square, ramp, pulse, noise, chirp",
           j.at("shape"));
    d.amplitude = number(j, path, "amplitude", 0.0);
    if (j.contains("frequency") && j.contains("period"))
      fail(join(path, "period"), "give either frequency or period, not both");
    d.frequency = number(j, path, "frequency", 0.0, kNonNegative, " >= 0 [Hz]");
    if (j.contains("period"))
      d.frequency = 1.0 / number(j, path, "period", 1.0, kPositive, " > 0 [s]");
    d.frequency_end = number(j, path, "frequency_end", 0.0, kNonNegative, " >= 0 [Hz]");
    d.phase = number(j, path, "phase", 0.0);
    d.offset = number(j, path, "offset", 0.0);
    d.start = number(j, path, "start", 0.0, kNonNegative, " >= 0 [s]");
    if (j.contains("duration") && !(j.at("duration").is_string() && j.at("duration") == "inf"))
      d.duration = number(j, path, "duration", 0.0, kPositive, " > 0 [s] or \"inf\"");
    d.pulse_width = number(j, path, "pulse_width", 0.0, kNonNegative, " >= 0 [s]");
    if (j.contains("seed")) {
      const json& s = j.at("seed");
      if (!s.is_number_unsigned()) fail(join(path, "seed"), "must be an integer >= 0", s);
      d.seed = s.get<std::uint64_t>();
    }
    d.sample_rate = number(j, path, "sample_rate", 100.0, kPositive, " > 0 [Hz]");
    // Cross-field rules (e.g. sine needs frequency > 0) live in sim::validate, shared with
    // the injector service; its message names the field.
    if (std::string err = sim::validate(d); !err.empty()) {
      const auto colon = err.find(':');
      fail(join(path, err.substr(0, colon)), err.substr(colon + 2));
    }
    return d;
  }

  fuzzy::RuleTable rules(const json& j, const std::string& path) const {
    if (j.is_string()) {
      if (j != "paper") fail(path, "must be \"paper\" or a 7x7 array of term names", j);
      return fuzzy::EngineConfig::paperRules();
    }
    if (!j.is_array() || j.size() != 7)
      fail(path, "must be \"paper\" or a 7x7 array of term names (rows edot, columns e)", j);
    fuzzy::RuleTable table{};
    for (std::size_t r = 0; r < 7; ++r) {
      const json& row = j[r];
      const std::string rp = path + "[" + std::to_string(r) + "]";
      if (!row.is_array() || row.size() != 7) fail(rp, "must be an array of 7 term names", row);
      for (std::size_t c = 0; c < 7; ++c) {
        int term = -1;
        for (int k = 0; k < fuzzy::kTerms; ++k)
          if (row[c].is_string() && row[c] == fuzzy::kTermNames[k]) term = k;
        if (term < 0)
          fail(rp + "[" + std::to_string(c) + "]", "must be one of NB, NM, NS, ZE, PS, PM, PB",
               row[c]);
        table[r][c] = term;
      }
    }
    return table;
  }

  rmpf::CompensationConfig controller(const json& j, const std::string& path,
                                      sim::EstimatorDesign& design) const {
    object(j, path, {"prediction_time", "nominal", "estimator", "fuzzy"});
    rmpf::CompensationConfig c;
    c.prediction_time = number(j, path, "prediction_time", 1.0, kPositive, " > 0 [s]");

    const std::string np = join(path, "nominal");
    const json& nj = child(j, "nominal");
    c.nominal.params = params(nj, np, {"options"});
    const json& no = child(nj, "options");
    object(no, join(np, "options"), {"drag", "gravity"});
    c.nominal.drag = boolean(no, join(np, "options"), "drag", true);
    c.nominal.gravity = boolean(no, join(np, "options"), "gravity", true);

    const std::string ep = join(path, "estimator");
    const json& ej = child(j, "estimator");
    object(ej, ep,
           {"phi_e", "phi_ed", "bandwidth", "gain", "form", "limit", "shadow_error",
            "free_response"});
    const estimator::Config ed;
    c.estimator.phi_e = vec4(ej, ep, "phi_e", ed.phi_e, kPositive, " > 0");
    c.estimator.phi_ed = vec4(ej, ep, "phi_ed", ed.phi_ed, kPositive, " > 0");
    // The gains follow from the bandwidth once dt is known (sim::chooseEstimatorGains).
    if (ej.contains("bandwidth") && ej.contains("gain"))
      fail(join(ep, "gain"), "give either bandwidth or gain, not both");
    if (ej.contains("gain")) {
      design.source = sim::EstimatorDesign::Source::kGain;
      c.estimator.gain = vec4(ej, ep, "gain", ed.gain, kPositive, " > 0 [s^-3]");
    } else if (ej.contains("bandwidth") &&
               !(ej.at("bandwidth").is_string() && ej.at("bandwidth") == "auto")) {
      design.source = sim::EstimatorDesign::Source::kBandwidth;
      design.requested = number(ej, ep, "bandwidth", 0.0,
                                 [](double v) { return v > 0.0 && v <= 1e6; },
                                 " > 0 [rad/s] or \"auto\"");
    }
    const std::string form = string(ej, ep, "form", "acceleration");
    if (form == "acceleration")
      c.estimator.form = estimator::Form::kAcceleration;
    else if (form == "paper")
      c.estimator.form = estimator::Form::kPaper;
    else
      fail(join(ep, "form"), "must be acceleration or paper", ej.at("form"));
    c.estimator.limit = vec4(ej, ep, "limit", ed.limit, kPositive, " > 0");
    c.estimator.shadow_error = boolean(ej, ep, "shadow_error", ed.shadow_error);
    c.estimator.free_response = boolean(ej, ep, "free_response", ed.free_response);

    const std::string fp = join(path, "fuzzy");
    const json& fj = child(j, "fuzzy");
    object(fj, fp, {"rules", "terms", "input", "e_range", "edot_range", "scale_mode", "gain"});
    const fuzzy::CompensatorConfig fd;
    if (fj.contains("rules")) c.fuzzy.engine.rules = rules(fj.at("rules"), join(fp, "rules"));
    if (string(fj, fp, "terms", "uniform") != "uniform")
      fail(join(fp, "terms"), "must be \"uniform\"", fj.at("terms"));
    c.fuzzy.e_range = vec4(fj, fp, "e_range", fd.e_range, kPositive, " > 0");
    c.fuzzy.edot_range = vec4(fj, fp, "edot_range", fd.edot_range, kPositive, " > 0");
    const std::string mode = string(fj, fp, "scale_mode", "estimate_magnitude");
    if (mode == "estimate_magnitude")
      c.fuzzy.scale_mode = fuzzy::ScaleMode::kEstimateMagnitude;
    else if (mode == "estimate")
      c.fuzzy.scale_mode = fuzzy::ScaleMode::kEstimate;
    else if (mode == "fixed")
      c.fuzzy.scale_mode = fuzzy::ScaleMode::kFixed;
    else
      fail(join(fp, "scale_mode"), "must be one of estimate_magnitude, estimate, fixed",
           fj.at("scale_mode"));
    c.fuzzy.gain = vec4(fj, fp, "gain", fd.gain);
    const std::string input = string(fj, fp, "input", "error");
    if (input == "error")
      c.fuzzy.input = fuzzy::FuzzyInput::kError;
    else if (input == "perturbation_error")
      c.fuzzy.input = fuzzy::FuzzyInput::kPerturbationError;
    else
      fail(join(fp, "input"), "must be error or perturbation_error", fj.at("input"));
    return c;
  }

  sim::Scenario scenario(const json& j) const {
    object(j, "",
           {"name", "description", "duration", "dt", "initial_state", "reference", "plant",
            "controller", "blend_time", "disturbances", "mode_plan", "link_switch_time",
            "pitch_window", "claims", "safety"},
           {"name", "duration", "dt", "reference"});
    sim::Scenario s;
    s.name = string(j, "", "name", "", true);
    if (s.name.empty()) fail("name", "must be a non-empty string", j.at("name"));
    (void)string(j, "", "description", "");
    s.duration = required(j, "", "duration", kPositive, " > 0 [s]");
    const double duration = s.duration;
    s.dt = required(j, "", "dt", [duration](double v) { return v > 0.0 && v <= duration; },
                    " > 0 and <= duration [s]");
    if (s.duration / s.dt > 1e9) fail("dt", "gives more than 1e9 steps", j.at("dt"));

    const json& ij = child(j, "initial_state");
    object(ij, "initial_state", {"q", "qd"});
    s.initial.q = vec4(ij, "initial_state", "q", Vec4::Zero());
    s.initial.qd = vec4(ij, "initial_state", "qd", Vec4::Zero());

    const json& rj = j.at("reference");
    object(rj, "reference", {"x", "z", "pitch", "link"}, {"x", "z", "pitch", "link"});
    for (int i = 0; i < plant::kDof; ++i)
      s.reference.axes[i] =
          axisReference(rj.at(plant::kAxisNames[i]), join("reference", plant::kAxisNames[i]));

    const json& pj = child(j, "plant");
    s.plant = params(pj, "plant", {"options"});
    const json& po = child(pj, "options");
    object(po, "plant.options", {"mass_variation", "drag", "gravity"});
    s.plant_options.mass_variation = boolean(po, "plant.options", "mass_variation", true);
    s.plant_options.drag = boolean(po, "plant.options", "drag", true);
    s.plant_options.gravity = boolean(po, "plant.options", "gravity", true);

    s.controller = controller(child(j, "controller"), "controller", s.estimator_design);
    s.blend_time = number(j, "", "blend_time", 0.5, kNonNegative, " >= 0 [s]");

    if (j.contains("disturbances")) {
      const json& dj = j.at("disturbances");
      if (!dj.is_array()) fail("disturbances", "must be an array of objects", dj);
      for (std::size_t i = 0; i < dj.size(); ++i) {
        sim::DisturbanceSpec d = disturbance(dj[i], "disturbances[" + std::to_string(i) + "]");
        for (const auto& other : s.disturbances)
          if (other.id == d.id)
            fail("disturbances[" + std::to_string(i) + "].id", "must be unique", dj[i].at("id"));
        s.disturbances.push_back(d);
      }
    }

    if (j.contains("mode_plan")) {
      const json& mj = j.at("mode_plan");
      if (!mj.is_array()) fail("mode_plan", "must be an array of {time, mode}", mj);
      s.mode_plan.switches.clear();
      double previous = 0.0;
      for (std::size_t i = 0; i < mj.size(); ++i) {
        const std::string p = "mode_plan[" + std::to_string(i) + "]";
        object(mj[i], p, {"time", "mode"}, {"time", "mode"});
        sim::ModeSwitch sw;
        sw.time = number(mj[i], p, "time", 0.0, [previous](double v) { return v >= previous; },
                         " >= 0 and >= the previous switch time [s]");
        previous = sw.time;
        if (!sim::parseMode(string(mj[i], p, "mode", "", true), sw.mode))
          fail(join(p, "mode"), "must be mpc or rmpf", mj[i].at("mode"));
        s.mode_plan.switches.push_back(sw);
      }
    }

    s.link_switch_time = number(j, "", "link_switch_time", 10.0,
                                [duration](double v) { return v >= 0.0 && v < duration; },
                                " >= 0 and < duration [s]");
    s.pitch_window = number(j, "", "pitch_window", 10.0, kPositive, " > 0 [s]");

    const json& sj = child(j, "safety");
    object(sj, "safety",
           {"actuator_limit", "disturbance_limit", "command_timeout", "hold_kp", "hold_kd"});
    const sim::SafetyConfig sd;
    s.safety.actuator_limit = vec4(sj, "safety", "actuator_limit", sd.actuator_limit, kPositive,
                                   " > 0 [N, N, N m, N m]");
    s.safety.disturbance_limit = vec4(sj, "safety", "disturbance_limit", sd.disturbance_limit,
                                      kPositive, " > 0 [N, N, N m, N m]");
    s.safety.command_timeout =
        number(sj, "safety", "command_timeout", sd.command_timeout,
               [](double v) { return v > 0.0 && v <= 10.0; }, " > 0 and <= 10 [s]");
    s.safety.hold_kp = vec4(sj, "safety", "hold_kp", sd.hold_kp, kNonNegative, " >= 0");
    s.safety.hold_kd = vec4(sj, "safety", "hold_kd", sd.hold_kd, kNonNegative, " >= 0");

    const json& cj = child(j, "claims");
    object(cj, "claims", {"c1_rmpf_link_rmse_max", "c1_mpc_link_rmse_min", "c2_band"});
    const sim::ClaimThresholds ct;
    s.claims.c1_rmpf_link_rmse_max =
        number(cj, "claims", "c1_rmpf_link_rmse_max", ct.c1_rmpf_link_rmse_max, kNonNegative, " >= 0");
    s.claims.c1_mpc_link_rmse_min =
        number(cj, "claims", "c1_mpc_link_rmse_min", ct.c1_mpc_link_rmse_min, kNonNegative, " >= 0");
    s.claims.c2_band = number(cj, "claims", "c2_band", ct.c2_band,
                              [](double v) { return v > 0.0 && v < 1.0; },
                              " > 0 and < 1 (a fraction of the reference's travel)");

    // The estimate stands for a perturbation force: beyond the thrust plus the largest
    // admitted disturbance it is wind-up, and mpc refuses a compensation past twice that
    // (rules.cpp; |u_fuzzy| <= |delta_est|, so the total stays inside then).
    s.controller.estimator.limit =
        s.controller.estimator.limit.cwiseMin(s.safety.actuator_limit + s.safety.disturbance_limit);

    // Last: the default bandwidth depends on dt, the gains and everything declared above.
    if (std::string err = sim::chooseEstimatorGains(s, s.estimator_design); !err.empty())
      fail("controller.estimator.bandwidth", err,
           child(child(j, "controller"), "estimator").at("bandwidth"));
    return s;
  }

 private:
  std::string source_;
};

}  // namespace

sim::Scenario parseScenario(std::string_view json_text, const std::string& source) {
  json j;
  try {
    j = json::parse(json_text.begin(), json_text.end());
  } catch (const json::parse_error& e) {
    // nlohmann's message is one line: "[json.exception.parse_error.101] parse error at line..."
    std::string what = e.what();
    const auto pos = what.find("] ");
    throw ConfigError(source + ": invalid JSON: " +
                      (pos == std::string::npos ? what : what.substr(pos + 2)));
  }
  return Parser(source).scenario(j);
}

sim::Scenario loadScenarioFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return parseScenario(buffer.str(), path);
}

}  // namespace uvms::config
