#include <uvms/sim/paper.hpp>

namespace uvms::sim {

ComparisonResult runComparison(const Scenario& scenario, SampleSink* mpc_sink,
                               SampleSink* rmpf_sink) {
  ComparisonResult out;
  NullSink null_sink;
  auto one = [&](Mode mode, SampleSink* extra, RunMetrics& metrics, bool& finite) {
    MetricsAccumulator acc(scenario.dt, scenario.link_switch_time, scenario.pitch_window);
    TeeSink tee(acc, extra ? *extra : null_sink);
    finite = runInProcess(scenario, ModePlan::constant(mode), tee).finite;
    metrics = acc.result();
  };
  one(Mode::kMpc, mpc_sink, out.mpc, out.mpc_finite);
  one(Mode::kRmpf, rmpf_sink, out.rmpf, out.rmpf_finite);
  out.claims = evaluateClaims(out.mpc, out.rmpf, scenario.claims);
  return out;
}

std::vector<RobustnessVariant> standardRobustnessVariants() {
  return {{"disturbance_x0.5", 0.5, 1.0},
          {"disturbance_x1", 1.0, 1.0},
          {"disturbance_x2", 2.0, 1.0},
          {"nominal_x0.8", 1.0, 0.8},
          {"nominal_x1.2", 1.0, 1.2}};
}

std::vector<RobustnessResult> runRobustness(
    const Scenario& base, const std::vector<RobustnessVariant>& variants,
    const std::function<void(const RobustnessResult&)>& progress) {
  std::vector<RobustnessResult> results;
  results.reserve(variants.size());
  for (const auto& v : variants) {
    results.push_back(
        {v, runComparison(scaledVariant(base, v.disturbance_scale, v.nominal_scale))});
    if (progress) progress(results.back());
  }
  return results;
}

}  // namespace uvms::sim
