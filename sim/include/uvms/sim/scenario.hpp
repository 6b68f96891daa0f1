#pragma once
/// @file A complete simulation scenario: what to run, against which plant, with which
/// controller configuration and which disturbances (see docs/scenario.md).
#include <string>
#include <vector>

#include <uvms/control/rmpf.hpp>
#include <uvms/sim/disturbance.hpp>
#include <uvms/sim/reference.hpp>

namespace uvms::sim {

enum class Mode { kMpc, kRmpf };
const char* modeName(Mode mode);
bool parseMode(std::string_view name, Mode& mode);

/// From `time` on, the loop runs `mode` (weight 0 for MPC, 1 for RMPF).
struct ModeSwitch {
  double time = 0.0;  ///< [s] >= 0
  Mode mode = Mode::kRmpf;
};

/// Mode plan: switches in non-decreasing time. Before the first switch the loop runs MPC.
/// A switch at step 0 sets the initial weight directly; later switches ramp the weight
/// linearly over round(blend_time / dt) steps (rmpf::BlendRamp).
struct ModePlan {
  std::vector<ModeSwitch> switches;
  static ModePlan constant(Mode mode) { return ModePlan{{ModeSwitch{0.0, mode}}}; }
};

/// Pass/fail thresholds of the paper's claims, fixed in the scenario file before results
/// (docs/scenario.md, "Claims").
struct ClaimThresholds {
  double c1_rmpf_link_rmse_max = 0.05;  ///< [rad] C1: RMPF link RMSE after switch <= this
  double c1_mpc_link_rmse_min = 0.10;   ///< [rad] C1: MPC link RMSE after switch >= this
  double c2_band = 0.02;  ///< C2: the settling band as a fraction of the pitch travel
};

/// What the plant service enforces whatever its inputs say (docs/reliability.md). The
/// defaults change nothing: no limit binds and the timeout only acts in realtime runs.
struct SafetyConfig {
  /// |tau_i| <= actuator_limit[i]: what the actuators can apply [N, N, N m, N m] (> 0); the
  /// plant (service and in-process loop) saturates every command to it. The default is the
  /// paper vehicle's, sized at twice the worst static load (docs/model.md, "Actuator limits").
  plant::Vec4 actuator_limit = plant::Vec4(400.0, 400.0, 600.0, 200.0);
  /// |force_i| <= disturbance_limit[i]: injected forces are saturated to it (> 0). The
  /// default is the actuator limit: a larger environmental force is one no controller of
  /// this vehicle can hold against (docs/model.md, "Disturbance limits").
  plant::Vec4 disturbance_limit = plant::Vec4(400.0, 400.0, 600.0, 200.0);
  /// Realtime: no fresh command for this long -> the plant's own hold law [s] (> 0).
  double command_timeout = 0.02;
  /// Hold law tau = h0(q) + kp (q_hold - q) - kd qd (h0: nominal gravity/buoyancy).
  plant::Vec4 hold_kp = plant::Vec4(400.0, 400.0, 200.0, 200.0);
  plant::Vec4 hold_kd = plant::Vec4(200.0, 200.0, 80.0, 80.0);
};

/// How the estimator bandwidth is chosen and what the sampling limit is at the scenario's dt.
struct EstimatorDesign {
  enum class Source { kAuto, kBandwidth, kGain };
  Source source = Source::kAuto;
  double requested = 0.0;  ///< kBandwidth: the file's bandwidth [rad/s]
  /// The faster of the nominal loop's natural frequency sqrt(K1) and the fastest periodic
  /// content the scenario declares (disturbances except noise, the link-mass variation, the
  /// reference) [rad/s]: what the default bandwidth is a decade above.
  double perturbation_frequency = 0.0;
  double bandwidth = 0.0;  ///< in force [rad/s] (every axis the same; kGain: axis 0's)
  /// Largest bandwidth whose loop tolerates an input delay as long as safety.command_timeout,
  /// the longest the plant applies a stale command before its hold [rad/s].
  double delay_limit = 0.0;
  double rule_limit = 0.0;    ///< largest bandwidth keeping half of every mode's decay [rad/s]
  double stable_limit = 0.0;  ///< largest stable bandwidth at dt [rad/s]
  /// Of the chosen loop (axis 0, estimator_design.hpp): least damping ratio of a pole pair,
  /// phase margin [rad] and delay margin [s] at the plant input.
  double damping_ratio = 0.0;
  double phase_margin = 0.0;
  double delay_margin = 0.0;
  /// |1 - T| at perturbation_frequency: the share of it left uncancelled; and where RMPF
  /// stops beating MPC, with how much it loses above that (estimator_design.hpp, Rejection).
  double residual_share = 0.0;
  double rejection_crossover = 0.0;
  double amplification_peak = 0.0;
};

struct Scenario {
  std::string name = "scenario";
  double duration = 20.0;  ///< [s] > 0
  double dt = 0.001;       ///< control and integration period [s] > 0
  plant::State initial;
  ReferenceSpec reference = ReferenceSpec::paper();
  plant::Params plant;  ///< the true plant
  plant::PlantOptions plant_options;
  rmpf::CompensationConfig controller;
  EstimatorDesign estimator_design;  ///< how controller.estimator.gain was chosen
  double blend_time = 0.5;  ///< [s] >= 0, mode-switch ramp length
  std::vector<DisturbanceSpec> disturbances;
  ModePlan mode_plan = ModePlan::constant(Mode::kRmpf);
  ClaimThresholds claims;
  double link_switch_time = 10.0;  ///< [s] start of the link RMSE window (C1)
  double pitch_window = 10.0;      ///< [s] end of the pitch peak-ratio window (C2)
  SafetyConfig safety;             ///< plant-side limits and fail-safe (optional "safety")

  /// Number of steps N = round(duration / dt).
  long steps() const;
  /// Schedule built from `disturbances`; empty string on success, else the first error.
  std::string buildSchedule(DisturbanceSchedule& schedule) const;
};

}  // namespace uvms::sim
