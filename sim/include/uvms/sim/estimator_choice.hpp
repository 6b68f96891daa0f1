#pragma once
/// @file The estimator gains a scenario runs with: from its stated bandwidth, or by default
/// a decade above the fastest perturbation it declares, within the sampling limit
/// (docs/control.md §4).
#include <string>

#include <uvms/sim/scenario.hpp>

namespace uvms::sim {

/// Decade rule factor: default bandwidth = kDecade * perturbation_frequency.
inline constexpr double kDecade = 10.0;

/// sqrt(K1) and the fastest declared periodic content [rad/s] (see EstimatorDesign).
double declaredPerturbationFrequency(const Scenario& scenario);

/// Per-axis gains for a bandwidth at the scenario's dt, without the sampling rule (the
/// sweep uses it up to the stability limit). Throws std::invalid_argument.
Vec4 gainsForBandwidth(const Scenario& scenario, double bandwidth);

/// Sets scenario.controller.estimator.gain from `design.source`: kAuto -> min(decade rule,
/// delay limit, rule limit); kBandwidth -> design.requested, which must be within the rule
/// limit (a delay margin below the command timeout is reported, not refused);
/// kGain -> the gains already set. Fills the rest of design. Returns "" or one line saying
/// what is allowed, e.g. "must be at most 48.2 rad/s at dt = 0.001 s (...) (got 60)".
std::string chooseEstimatorGains(Scenario& scenario, EstimatorDesign& design);

}  // namespace uvms::sim
