#pragma once
/// @file Streaming tracking metrics (constant memory) and the paper's Section V claims.
#include <array>
#include <string>
#include <utility>
#include <vector>

#include <uvms/sim/runner.hpp>

namespace uvms::sim {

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
  double energy = 0.0;           ///< integral tau^2 dt, [N^2 s] or [N^2 m^2 s]
  double total_variation = 0.0;  ///< sum |tau_{k+1} - tau_k|
};

struct RunMetrics {
  std::array<AxisMetrics, plant::kDof> axes;
  double link_rmse_after_switch = 0.0;  ///< link RMSE over t >= link_switch_time [rad]
  /// Pitch error over [0, pitch_window]: |largest extremum of the second lobe| / |extremum
  /// of the first lobe|, a lobe ending at a sign change of e; 0 when e never changes sign.
  double pitch_peak_ratio = 0.0;
  double pitch_first_peak = 0.0;   ///< signed extremum of the first lobe [rad]
  double pitch_second_peak = 0.0;  ///< signed extremum after the crossing [rad] (0 if none)
  long samples = 0;
};

/// Accumulates RunMetrics from samples, constant memory.
class MetricsAccumulator final : public SampleSink {
 public:
  /// link_switch_time, pitch_window [s]; dt [s] weights the integrals.
  MetricsAccumulator(double dt, double link_switch_time, double pitch_window);
  void consume(const Sample& s) override;
  RunMetrics result() const;

 private:
  double dt_;
  double link_switch_time_;
  double pitch_window_;
  long n_ = 0;
  std::array<double, plant::kDof> sum_e2_{};
  std::array<double, plant::kDof> q_max_{}, q_min_{}, qd_max_{}, qd_min_{};
  Vec4 tau_prev_ = Vec4::Zero();
  RunMetrics m_;
  double link_sum_e2_ = 0.0;
  long link_n_ = 0;
  int pitch_sign_ = 0;  ///< sign of the first lobe, 0 until e leaves 0
  bool pitch_crossed_ = false;
  double pitch_peak1_ = 0.0;  ///< |e| max in the first lobe
  double pitch_peak2_ = 0.0;  ///< |e| max of opposite sign after the crossing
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
