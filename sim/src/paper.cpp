#include <uvms/sim/paper.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <uvms/control/estimator_design.hpp>
#include <uvms/control/mpc.hpp>
#include <uvms/sim/estimator_choice.hpp>

namespace uvms::sim {

namespace {

constexpr double kTwoPi = 6.283185307179586;
// Disturbance magnitudes of the paper's Fig. 6 per axis [N, N, N m, N m]: the scale of the
// robustness shapes and of the Monte-Carlo amplitudes.
const Vec4 kPaperAmplitude(10.0, 10.0, 5.0, 5.0);

Scenario withDisturbances(const Scenario& base, std::vector<DisturbanceSpec> d) {
  Scenario s = base;
  s.disturbances = std::move(d);
  return s;
}

DisturbanceSpec component(const std::string& id, int axis, DisturbanceShape shape, double amplitude) {
  DisturbanceSpec d;
  d.id = id;
  d.axis = axis;
  d.shape = shape;
  d.amplitude = amplitude;
  return d;
}

// One set of the same shape on every axis, at the paper's magnitudes.
std::vector<DisturbanceSpec> shapeSet(const Scenario& base, DisturbanceShape shape) {
  std::vector<DisturbanceSpec> out;
  for (int i = 0; i < plant::kDof; ++i) {
    const std::string id = std::string(shapeName(shape)) + "_" + plant::kAxisNames[i];
    const double a = kPaperAmplitude[i] * (i % 2 == 0 ? 1.0 : -1.0);
    DisturbanceSpec d = component(id, i, shape, a);
    switch (shape) {
      case DisturbanceShape::kStep:  // staggered switch-on, so each axis sees a clean step
        d.start = 2.0 + 4.0 * i;
        break;
      case DisturbanceShape::kPulse:
        d.frequency = 0.25;
        d.pulse_width = 1.0;
        d.start = 1.0 + 0.5 * i;
        break;
      case DisturbanceShape::kRamp:  // reaches 2x the paper magnitude at the end
        d.amplitude = 2.0 * a / base.duration;
        break;
      case DisturbanceShape::kNoise:
        d.amplitude = 0.5 * kPaperAmplitude[i];
        d.seed = 11 + static_cast<std::uint64_t>(i);
        break;
      case DisturbanceShape::kChirp:
        d.frequency = 0.01;
        d.frequency_end = base.estimator_design.bandwidth / kTwoPi;
        d.duration = base.duration;
        break;
      case DisturbanceShape::kSine: case DisturbanceShape::kSquare:
        d.frequency = 0.25;
        break;
    }
    out.push_back(d);
  }
  return out;
}

// Deterministic random numbers (splitmix64), the same on every platform.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  double uniform() {  // [0, 1)
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int n) { return std::min(n - 1, static_cast<int>(uniform() * n)); }

 private:
  std::uint64_t state_;
};

}  // namespace

RunOutcome runMetrics(const Scenario& scenario, Mode mode, SampleSink* sink) {
  NullSink null_sink;
  MetricsAccumulator acc(metricsWindows(scenario));
  TeeSink tee(acc, sink ? *sink : null_sink);
  RunOutcome out;
  out.finite = runInProcess(scenario, ModePlan::constant(mode), tee).finite;
  out.metrics = acc.result();
  return out;
}

ComparisonResult runComparison(const Scenario& scenario, SampleSink* mpc_sink,
                               SampleSink* rmpf_sink) {
  ComparisonResult out;
  const RunOutcome mpc = runMetrics(scenario, Mode::kMpc, mpc_sink);
  const RunOutcome rmpf = runMetrics(scenario, Mode::kRmpf, rmpf_sink);
  out.mpc = mpc.metrics;
  out.mpc_finite = mpc.finite;
  out.rmpf = rmpf.metrics;
  out.rmpf_finite = rmpf.finite;
  out.claims = evaluateClaims(out.mpc, out.rmpf, scenario.claims);
  return out;
}

Scenario ablationScenario(const Scenario& base, const std::string& name) {
  Scenario s = base;
  if (name == "mpc_estimator") {
    s.controller.fuzzy.scale_mode = fuzzy::ScaleMode::kFixed;
    s.controller.fuzzy.gain = Vec4::Zero();
  } else if (name == "rmpf_paper") {
    // Eq. 40 with a constant xi (this project's earlier rule xi = (50 M0^2)^-1), no shadow
    // error, no free-response subtraction, eq. 44's u_fuzzy = rho delta_est.
    s.controller.estimator.form = estimator::Form::kPaper;
    s.controller.estimator.gain = Vec4::Constant(50.0);
    s.controller.estimator.shadow_error = false;
    s.controller.estimator.free_response = false;
    s.controller.fuzzy.scale_mode = fuzzy::ScaleMode::kEstimate;
  }
  return s;
}

std::vector<AblationEntry> runAblation(const Scenario& base) {
  const std::vector<std::pair<std::string, std::string>> entries = {
      {"mpc", "plain MPC (eq. 29 without delta_est)"},
      {"mpc_estimator", "MPC + the designed estimator, no fuzzy term"},
      {"rmpf_paper", "RMPF as printed: eq. 40 with constant xi = (50 M0^2)^-1, no shadow error "
                     "or free-response subtraction, eq. 44 u_fuzzy = rho delta_est"},
      {"rmpf", "RMPF as designed: estimator + fuzzy term (rho |delta_est|)"}};
  std::vector<AblationEntry> out;
  for (const auto& [name, description] : entries)
    out.push_back({name, description,
                   runMetrics(ablationScenario(base, name), name == "mpc" ? Mode::kMpc : Mode::kRmpf)});
  return out;
}

SweepResult runBandwidthSweep(const Scenario& base, double from, int points) {
  SweepResult out;
  out.mpc = runMetrics(base, Mode::kMpc);
  out.default_bandwidth = base.estimator_design.bandwidth;
  out.delay_limit = base.estimator_design.delay_limit;
  out.rule_limit = base.estimator_design.rule_limit;
  out.stable_limit = base.estimator_design.stable_limit;
  // Log-spaced in the gain, which the bandwidth follows monotonically but with a jump where
  // the estimate overtakes the MPC loop (estimator_design.hpp); each point reports its own.
  const Vec4 g_from = gainsForBandwidth(base, from);
  const Vec4 g_to = gainsForBandwidth(base, 0.999 * out.stable_limit);
  const mpc::MpcLaw law(base.controller.nominal, base.controller.prediction_time);
  const estimator::AxisLoop loop = estimator::axisLoop(
      law.k1(), law.k2(), base.controller.estimator.phi_e[0], base.controller.estimator.phi_ed[0]);
  for (int i = 0; i < points; ++i) {
    const double f = points > 1 ? static_cast<double>(i) / (points - 1) : 0.0;
    Scenario s = base;
    s.controller.estimator.gain =
        (g_from.array().log() + f * (g_to.array().log() - g_from.array().log())).exp().matrix();
    const double bw = estimator::bandwidthOf(loop, s.controller.estimator.gain[0]);
    out.points.push_back({bw, bw <= out.rule_limit, runMetrics(s, Mode::kRmpf)});
  }
  return out;
}

std::vector<RobustnessCase> robustnessCases(const Scenario& base) {
  std::vector<RobustnessCase> out;
  for (double k : {0.5, 2.0}) {
    Scenario s = base;
    for (auto& d : s.disturbances) {
      d.amplitude *= k;
      d.offset *= k;
    }
    out.push_back({"disturbance", k == 0.5 ? "x0.5" : "x2", s});
  }
  for (DisturbanceShape shape : {DisturbanceShape::kStep, DisturbanceShape::kPulse,
                                 DisturbanceShape::kRamp, DisturbanceShape::kNoise,
                                 DisturbanceShape::kChirp})
    out.push_back({"shape", shapeName(shape), withDisturbances(base, shapeSet(base, shape))});

  struct Param {
    const char* name;
    double plant::Params::*scalar;
    Vec4 plant::Params::*vector;
  };
  const Param params[] = {{"vehicle_mass", &plant::Params::vehicle_mass, nullptr},
                          {"vehicle_radius", &plant::Params::vehicle_radius, nullptr},
                          {"vehicle_inertia", &plant::Params::vehicle_inertia, nullptr},
                          {"vehicle_displaced_mass", &plant::Params::vehicle_displaced_mass, nullptr},
                          {"link_mass", &plant::Params::link_mass, nullptr},
                          {"link_length", &plant::Params::link_length, nullptr},
                          {"link_displaced_mass", &plant::Params::link_displaced_mass, nullptr},
                          {"added_mass", nullptr, &plant::Params::added_mass},
                          {"drag", nullptr, &plant::Params::drag}};
  for (const Param& p : params) {
    for (double k : {0.8, 1.2}) {
      Scenario s = base;
      plant::Params& n = s.controller.nominal.params;
      if (p.scalar != nullptr) n.*p.scalar *= k;
      if (p.vector != nullptr) n.*p.vector *= k;
      out.push_back({"nominal", std::string(p.name) + (k < 1.0 ? "-20%" : "+20%"), s});
    }
  }
  for (double dt : {0.0005, 0.001, 0.002, 0.005}) {
    Scenario s = base;
    s.dt = dt;
    EstimatorDesign design = base.estimator_design;
    std::string name = "dt=" + std::to_string(static_cast<int>(std::lround(dt * 1e4))) + "e-4";
    if (!chooseEstimatorGains(s, design).empty()) {
      design.source = EstimatorDesign::Source::kAuto;  // the file's bandwidth is past this dt's rule
      (void)chooseEstimatorGains(s, design);
      name += " (auto bandwidth)";
    }
    s.estimator_design = design;
    out.push_back({"period", name, s});
  }
  return out;
}

std::vector<RobustnessResult> runRobustness(
    const std::vector<RobustnessCase>& cases,
    const std::function<void(const RobustnessResult&)>& progress) {
  std::vector<RobustnessResult> results;
  results.reserve(cases.size());
  for (const auto& c : cases) {
    results.push_back({c.group, c.name, runComparison(c.scenario)});
    if (progress) progress(results.back());
  }
  return results;
}

std::vector<Scenario> monteCarloProfiles(const Scenario& base, const MonteCarloSpec& spec) {
  const double f_max = spec.max_frequency > 0.0
                           ? spec.max_frequency
                           : base.estimator_design.perturbation_frequency / kTwoPi;
  const DisturbanceShape shapes[] = {DisturbanceShape::kStep,  DisturbanceShape::kSine,
                                     DisturbanceShape::kSquare, DisturbanceShape::kRamp,
                                     DisturbanceShape::kPulse, DisturbanceShape::kNoise,
                                     DisturbanceShape::kChirp};
  std::vector<Scenario> out;
  for (int p = 0; p < spec.profiles; ++p) {
    Random rng(spec.seed * 1000003ull + static_cast<std::uint64_t>(p));
    auto frequency = [&] {
      return spec.min_frequency * std::pow(f_max / spec.min_frequency, rng.uniform());
    };
    std::vector<DisturbanceSpec> ds;
    for (int axis = 0; axis < plant::kDof; ++axis) {
      const int n = rng.integer(3);
      for (int c = 0; c < n; ++c) {
        const DisturbanceShape shape = shapes[rng.integer(7)];
        const std::string id =
            "mc" + std::to_string(p) + "_" + plant::kAxisNames[axis] + std::to_string(c);
        const double a_max = spec.amplitude_scale * kPaperAmplitude[axis];
        DisturbanceSpec d = component(id, axis, shape, rng.uniform(-a_max, a_max));
        d.start = rng.uniform(0.0, 0.75 * base.duration);
        const double remaining = base.duration - d.start;
        if (shape == DisturbanceShape::kChirp || rng.uniform() < 0.5)
          d.duration = std::max(1.0, rng.uniform(1.0, remaining));
        switch (shape) {
          case DisturbanceShape::kSine: case DisturbanceShape::kSquare:
            d.frequency = frequency();
            d.phase = rng.uniform(0.0, kTwoPi);
            break;
          case DisturbanceShape::kPulse:
            d.frequency = frequency();
            d.pulse_width = rng.uniform(0.1, 0.9) / d.frequency;
            break;
          case DisturbanceShape::kRamp:  // slope: reaches at most a_max within the run
            d.amplitude /= std::max(1.0, std::min(remaining, d.duration));
            break;
          case DisturbanceShape::kNoise:
            d.amplitude *= 0.5;
            d.seed = static_cast<std::uint64_t>(rng.uniform() * 1e9);
            break;
          case DisturbanceShape::kChirp:
            d.frequency = spec.min_frequency;
            d.frequency_end = frequency();
            break;
          case DisturbanceShape::kStep:
            break;
        }
        ds.push_back(d);
      }
    }
    out.push_back(withDisturbances(base, ds));
    out.back().plant_options.mass_variation = base.plant_options.mass_variation && spec.mass_variation;
  }
  return out;
}

}  // namespace uvms::sim

namespace uvms::sim {

MonteCarloResult runMonteCarlo(const Scenario& base, const MonteCarloSpec& spec) {
  MonteCarloResult out;
  out.spec = spec;
  if (out.spec.max_frequency <= 0.0)
    out.spec.max_frequency = base.estimator_design.perturbation_frequency / kTwoPi;
  const std::vector<Scenario> profiles = monteCarloProfiles(base, out.spec);
  std::array<std::vector<double>, plant::kDof> ratios, fuzzy_ratios;
  out.worst_ratio.fill(0.0);
  for (std::size_t p = 0; p < profiles.size(); ++p) {
    const RunOutcome mpc = runMetrics(profiles[p], Mode::kMpc);
    const RunOutcome rmpf = runMetrics(profiles[p], Mode::kRmpf);
    const RunOutcome no_fuzzy = runMetrics(ablationScenario(profiles[p], "mpc_estimator"), Mode::kRmpf);
    ++out.profiles;
    for (int i = 0; i < plant::kDof; ++i) {
      const double r = rmpf.metrics.axes[i].rmse / no_fuzzy.metrics.axes[i].rmse;
      fuzzy_ratios[static_cast<std::size_t>(i)].push_back(r);
      if (rmpf.finite && r <= 1.0) ++out.fuzzy_not_worse[i];
    }
    if (!mpc.finite || !rmpf.finite) ++out.not_finite;
    bool all = rmpf.finite;
    for (int i = 0; i < plant::kDof; ++i) {
      const double r = rmpf.finite ? rmpf.metrics.axes[i].rmse / mpc.metrics.axes[i].rmse
                                   : std::numeric_limits<double>::infinity();
      ratios[static_cast<std::size_t>(i)].push_back(r);
      if (r <= 1.0) ++out.axis_better[i];
      else all = false;
      if (r > out.worst_ratio[i]) {
        out.worst_ratio[i] = r;
        out.worst_profile[i] = static_cast<int>(p);
      }
    }
    if (all) ++out.all_axes_better;
  }
  auto median = [](std::vector<double>& v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  for (int i = 0; i < plant::kDof; ++i) {
    out.median_ratio[i] = median(ratios[static_cast<std::size_t>(i)]);
    out.fuzzy_median_ratio[i] = median(fuzzy_ratios[static_cast<std::size_t>(i)]);
  }
  return out;
}

PaperReport runPaperReport(const Scenario& scenario, bool full, SampleSink* mpc_sink,
                           SampleSink* rmpf_sink) {
  PaperReport report;
  report.comparison = runComparison(scenario, mpc_sink, rmpf_sink);
  report.ablation = runAblation(scenario);
  if (!full) return report;
  report.has_sweep = true;
  report.sweep = runBandwidthSweep(scenario, 0.3, 24);
  report.robustness = runRobustness(robustnessCases(scenario));
  MonteCarloSpec within;
  MonteCarloSpec beyond;
  beyond.seed = 2;
  beyond.max_frequency = 2.0;
  MonteCarloSpec constant_mass = beyond;
  constant_mass.seed = 3;
  constant_mass.mass_variation = false;
  report.monte_carlo = {runMonteCarlo(scenario, within), runMonteCarlo(scenario, beyond),
                        runMonteCarlo(scenario, constant_mass)};
  return report;
}

}  // namespace uvms::sim
