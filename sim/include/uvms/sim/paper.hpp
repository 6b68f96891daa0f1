#pragma once
/// @file The paper comparison: MPC and RMPF on one scenario, their metrics and claims, the
/// ablation, the bandwidth sweep and the robustness sets (docs/scenario.md, docs/results.md).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <uvms/sim/metrics.hpp>

namespace uvms::sim {

struct ComparisonResult {
  RunMetrics mpc;
  RunMetrics rmpf;
  bool mpc_finite = true;
  bool rmpf_finite = true;
  std::vector<ClaimResult> claims;
};

/// One in-process run of a scenario under a constant mode; metrics plus whether it stayed
/// finite. sink (may be null) also receives every sample.
struct RunOutcome {
  RunMetrics metrics;
  bool finite = true;
};
RunOutcome runMetrics(const Scenario& scenario, Mode mode, SampleSink* sink = nullptr);

/// Runs MPC (weight 0 throughout) and RMPF (weight 1 throughout) on the scenario.
/// mpc_sink / rmpf_sink (may be null) also receive every sample.
ComparisonResult runComparison(const Scenario& scenario, SampleSink* mpc_sink = nullptr,
                               SampleSink* rmpf_sink = nullptr);

/// The ablation: what the estimator and the fuzzy compensator each contribute.
struct AblationEntry {
  std::string name;  ///< mpc, mpc_estimator, rmpf_paper, rmpf
  std::string description;
  RunOutcome outcome;
};
/// The scenario with the ablation entry's controller (name as in AblationEntry).
Scenario ablationScenario(const Scenario& base, const std::string& name);
std::vector<AblationEntry> runAblation(const Scenario& base);

/// RMPF at bandwidths log-spaced from `from` to the sampled loop's stability limit.
struct SweepPoint {
  double bandwidth = 0.0;  ///< [rad/s]
  bool within_rule = true;  ///< within the sampling rule (the limit a file may ask for)
  RunOutcome rmpf;
};
struct SweepResult {
  RunOutcome mpc;
  double default_bandwidth = 0.0;
  double delay_limit = 0.0;
  double rule_limit = 0.0;
  double stable_limit = 0.0;
  std::vector<SweepPoint> points;
};
SweepResult runBandwidthSweep(const Scenario& base, double from, int points);

/// One robustness case: the base scenario changed in one respect.
struct RobustnessCase {
  std::string group;  ///< disturbance, shape, nominal, period
  std::string name;
  Scenario scenario;
};
/// Disturbances x0.5 and x2; steps, pulses, ramps, noise and a chirp up to the estimator
/// bandwidth instead of the scenario's disturbances; each nominal parameter at -20 % and
/// +20 % alone; control periods 0.5, 1, 2 and 5 ms (gains re-chosen at each). The
/// estimator keeps the base design except where dt changes.
std::vector<RobustnessCase> robustnessCases(const Scenario& base);

struct RobustnessResult {
  std::string group;
  std::string name;
  ComparisonResult result;
};
std::vector<RobustnessResult> runRobustness(
    const std::vector<RobustnessCase>& cases,
    const std::function<void(const RobustnessResult&)>& progress = {});

/// Random disturbance profiles, seeded, within stated ranges (docs/scenario.md,
/// "Monte-Carlo set"): per axis 0-2 components of a random shape (step, sine, square, ramp,
/// pulse, noise, chirp), |amplitude| up to amplitude_scale x the axis' reference amplitude
/// (X, Z 10 N; pitch, link 5 N m), frequencies log-uniform in [min_frequency, max_frequency]
/// Hz, random start and duration. The base scenario's own disturbances are replaced; the
/// estimator keeps the base design.
struct MonteCarloSpec {
  int profiles = 100;
  std::uint64_t seed = 1;
  double amplitude_scale = 2.0;
  double min_frequency = 0.01;  ///< [Hz]
  /// [Hz]; 0 = the base's declared perturbation frequency / 2 pi (the band the default
  /// design is chosen for).
  double max_frequency = 0.0;
  /// false: the plant's link mass stays constant, so the random disturbances are the whole
  /// perturbation instead of riding on the mass variation.
  bool mass_variation = true;
};
std::vector<Scenario> monteCarloProfiles(const Scenario& base, const MonteCarloSpec& spec);

struct MonteCarloResult {
  MonteCarloSpec spec;  ///< with max_frequency resolved
  int profiles = 0;
  int all_axes_better = 0;  ///< profiles with RMPF RMSE <= MPC RMSE on every axis
  std::array<int, plant::kDof> axis_better{};
  std::array<double, plant::kDof> worst_ratio{};  ///< max RMPF/MPC RMSE over profiles
  std::array<int, plant::kDof> worst_profile{};
  std::array<double, plant::kDof> median_ratio{};
  /// The fuzzy term across the set: profiles where RMPF's RMSE is at most that of the same
  /// loop without it (ablation "mpc_estimator"), and the median of RMPF / without.
  std::array<int, plant::kDof> fuzzy_not_worse{};
  std::array<double, plant::kDof> fuzzy_median_ratio{};
  int not_finite = 0;  ///< profiles where a run did not stay finite
};
MonteCarloResult runMonteCarlo(const Scenario& base, const MonteCarloSpec& spec);

/// Everything `uvms-sim paper` reports; the optional parts are empty when skipped.
struct PaperReport {
  ComparisonResult comparison;
  std::vector<AblationEntry> ablation;
  bool has_sweep = false;
  SweepResult sweep;
  std::vector<RobustnessResult> robustness;
  std::vector<MonteCarloResult> monte_carlo;  ///< the sets of runPaperReport, in that order
};

/// The whole report: comparison (samples to the sinks, may be null) and ablation; with
/// `full`, also the sweep (0.3 rad/s to the stability limit), the robustness cases and three
/// Monte-Carlo sets of 100 profiles: within the declared band (seed 1), up to 2 Hz (seed 2),
/// and up to 2 Hz on a plant of constant link mass (seed 3).
PaperReport runPaperReport(const Scenario& scenario, bool full, SampleSink* mpc_sink = nullptr,
                           SampleSink* rmpf_sink = nullptr);

}  // namespace uvms::sim
