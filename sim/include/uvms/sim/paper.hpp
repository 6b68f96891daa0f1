#pragma once
/// @file The paper comparison: MPC and RMPF on one scenario, their metrics and claims,
/// and the robustness variants.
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

/// Runs MPC (weight 0 throughout) and RMPF (weight 1 throughout) on the scenario.
/// mpc_sink / rmpf_sink (may be null) also receive every sample.
ComparisonResult runComparison(const Scenario& scenario, SampleSink* mpc_sink = nullptr,
                               SampleSink* rmpf_sink = nullptr);

struct RobustnessVariant {
  std::string name;
  double disturbance_scale = 1.0;
  double nominal_scale = 1.0;
};

/// disturbance x0.5, x1, x2 and nominal model x0.8, x1.2.
std::vector<RobustnessVariant> standardRobustnessVariants();

struct RobustnessResult {
  RobustnessVariant variant;
  ComparisonResult result;
};

/// Runs runComparison on each variant; progress (may be empty) is called after each.
std::vector<RobustnessResult> runRobustness(
    const Scenario& base, const std::vector<RobustnessVariant>& variants,
    const std::function<void(const RobustnessResult&)>& progress = {});

}  // namespace uvms::sim
