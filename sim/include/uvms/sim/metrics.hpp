#pragma once
/// @file Streaming tracking metrics (constant memory) and the paper's Section V claims.
#include <array>
#include <string>
#include <utility>
#include <vector>

#include <uvms/sim/runner.hpp>

namespace uvms::sim {

/// Least-squares damping ratio of an error signal: fits e'' + a1 e' + a0 e = 0 to the samples
/// (e'' by central differences of e'), zeta = a1 / (2 sqrt(a0)), omega = sqrt(a0). Exact for
/// any free second-order response (under-, critically or overdamped); for a forced response
/// it is the best second-order description. Constant memory.
class DampingFit {
 public:
  explicit DampingFit(double dt) : dt_(dt) {}
  /// The next sample, dt after the previous one.
  void add(double e, double ed);
  /// False when no decaying or oscillating second-order fit exists (a0 <= 0, or too few or
  /// degenerate samples); zeta and omega are then left unchanged.
  bool result(double& zeta, double& omega) const;

 private:
  double dt_;
  long n_ = 0;
  double e_prev_ = 0.0, ed_prev_ = 0.0, ed_prev2_ = 0.0;
  double s_ee_ = 0.0, s_edd_ = 0.0, s_eed_ = 0.0, s_fe_ = 0.0, s_fed_ = 0.0;
};

/// Overshoot and band reversals of a tracking error relative to the reference's travel
/// (docs/scenario.md, "Claims"): defined for any response, nothing divides by a measured peak.
class ReversalMeter {
 public:
  /// travel: q_d(end) - q_d(start) of the window; band_fraction: band as a fraction of it.
  ReversalMeter(double travel, double band_fraction);
  void add(double e);
  double travel() const { return travel_; }
  double band() const { return band_; }
  /// max(0, max sign(travel) e) / |travel| (0 when travel is 0).
  double overshoot() const;
  /// Passes of e from beyond -band to beyond +band or back.
  long reversals() const { return reversals_; }

 private:
  double travel_;
  double band_;
  double lead_ = 0.0;
  int side_ = 0;
  long reversals_ = 0;
};

/// Per-axis figures of one run; e = q - q_d, integrals by the left rectangle rule over
/// the samples (each sample stands for [t_k, t_k + dt)).
struct AxisMetrics {
  double rmse = 0.0;           ///< sqrt(mean e^2), axis units
  double iae = 0.0;            ///< integral |e| dt
  double itae = 0.0;           ///< integral t |e| dt
  double max_abs_error = 0.0;  ///< max |e|
  /// How far q leaves the reference's envelope [min q_d, max q_d] of the whole run:
  /// max(0, max q - max q_d) + max(0, min q_d - min q), axis units.
  double overshoot = 0.0;
  double energy = 0.0;           ///< integral tau_applied^2 dt, [N^2 s] or [N^2 m^2 s]
  double total_variation = 0.0;  ///< sum |tau_applied_{k+1} - tau_applied_k|
  double peak_command = 0.0;     ///< max |tau| the controller commanded
  double saturated_time = 0.0;   ///< time the command exceeded the actuator limit [s]
  /// Identified damping ratio and natural frequency of e over [0, damping window]
  /// (DampingFit); identified = false when no second-order fit exists.
  bool damping_identified = false;
  double damping_ratio = 0.0;
  double natural_frequency = 0.0;  ///< [rad/s]
};

/// C2's measures of the pitch error over [0, pitch_window] (ReversalMeter).
struct PitchDamping {
  double travel = 0.0;     ///< [rad]
  double band = 0.0;       ///< [rad]
  double overshoot = 0.0;  ///< fraction of |travel|
  long reversals = 0;
};

struct RunMetrics {
  std::array<AxisMetrics, plant::kDof> axes;
  double link_rmse_after_switch = 0.0;  ///< link RMSE over t >= link_switch_time [rad]
  PitchDamping pitch;
  long samples = 0;
};

/// What the accumulator needs to know of the scenario.
struct MetricsWindows {
  double dt = 0.001;               ///< [s] weights the integrals
  double link_switch_time = 10.0;  ///< [s] start of the link RMSE window
  double damping_window = 10.0;    ///< [s] end of the pitch reversal and damping-fit window
  Vec4 travel = Vec4::Zero();      ///< q_d(damping_window) - q_d(0) per axis
  double band_fraction = 0.02;     ///< C2 band, fraction of the travel
  Vec4 actuator_limit = Vec4::Constant(1e300);  ///< for saturated_time
};

/// The windows of a scenario (travel from its reference).
MetricsWindows metricsWindows(const Scenario& scenario);

/// Accumulates RunMetrics from samples, constant memory.
class MetricsAccumulator final : public SampleSink {
 public:
  explicit MetricsAccumulator(const MetricsWindows& windows);
  void consume(const Sample& s) override;
  RunMetrics result() const;

 private:
  MetricsWindows w_;
  long n_ = 0;
  std::array<double, plant::kDof> sum_e2_{};
  std::array<double, plant::kDof> q_max_{}, q_min_{}, qd_max_{}, qd_min_{};
  Vec4 tau_prev_ = Vec4::Zero();
  RunMetrics m_;
  double link_sum_e2_ = 0.0;
  long link_n_ = 0;
  std::array<DampingFit, plant::kDof> fits_;
  ReversalMeter pitch_;
};

/// One claim of the paper's Section V and whether this run reproduces it.
struct ClaimResult {
  std::string id;
  std::string text;       ///< the paper's words
  std::string criterion;  ///< human-readable test with its thresholds
  bool reproduced = false;
  std::vector<std::pair<std::string, double>> numbers;
};

/// C1 link_tracks_under_switched_disturbance and C2 pitch_damping (docs/scenario.md).
std::vector<ClaimResult> evaluateClaims(const RunMetrics& mpc, const RunMetrics& rmpf,
                                        const ClaimThresholds& thresholds);

}  // namespace uvms::sim
