#pragma once
/// @file Comparing a distributed run with the in-process run, and the mode-switch
/// transient (largest per-step change of the command inside vs outside the blend).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <uvms/sim/runner.hpp>

namespace uvms::launch {

/// {max_abs_diff, signals: {name: max |a - b|}, rows: [a, b], mode_mismatches}. Every
/// logged numeric signal of the CSV (t, weight, q, qd, ref, refd, tau, tau_mpc, dest,
/// rho, ufz, dist); a row-count mismatch makes max_abs_diff infinite (null in JSON).
nlohmann::json compareRuns(const std::vector<sim::Sample>& a, const std::vector<sim::Sample>& b);
/// The max_abs_diff of compareRuns as a number (inf when rows differ).
double maxAbsDiff(const nlohmann::json& comparison);

/// {switch_step, switch_time, blend_steps, max_dtau_in_blend, max_dtau_in_blend_step,
/// max_dtau_outside, max_dtau_outside_step}: |Δτ|_k = max over axes |τ_k - τ_{k-1}|, the
/// blend being [switch_step, switch_step + blend_steps]; the switch step is the first row
/// logged in rmpf mode after an mpc row.
nlohmann::json switchTransient(const std::vector<sim::Sample>& rows, double dt, double blend_time);

}  // namespace uvms::launch
