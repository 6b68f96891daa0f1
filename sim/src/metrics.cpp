#include <uvms/sim/metrics.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace uvms::sim {

MetricsAccumulator::MetricsAccumulator(double dt, double link_switch_time, double pitch_window)
    : dt_(dt), link_switch_time_(link_switch_time), pitch_window_(pitch_window) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  q_max_.fill(-inf);
  qd_max_.fill(-inf);
  q_min_.fill(inf);
  qd_min_.fill(inf);
}

void MetricsAccumulator::consume(const Sample& s) {
  // Window edges compare with half a step of slack so t_k = k dt lands where intended.
  const double slack = 0.5 * dt_;
  for (int i = 0; i < plant::kDof; ++i) {
    AxisMetrics& a = m_.axes[i];
    const double e = s.q[i] - s.q_d[i];
    const double ae = std::abs(e);
    sum_e2_[i] += e * e;
    a.iae += ae * dt_;
    a.itae += s.t * ae * dt_;
    a.max_abs_error = std::max(a.max_abs_error, ae);
    q_max_[i] = std::max(q_max_[i], s.q[i]);
    q_min_[i] = std::min(q_min_[i], s.q[i]);
    qd_max_[i] = std::max(qd_max_[i], s.q_d[i]);
    qd_min_[i] = std::min(qd_min_[i], s.q_d[i]);
    a.energy += s.tau[i] * s.tau[i] * dt_;
    if (n_ > 0) a.total_variation += std::abs(s.tau[i] - tau_prev_[i]);
  }
  tau_prev_ = s.tau;
  ++n_;

  if (s.t >= link_switch_time_ - slack) {
    const double e = s.q[plant::kLink] - s.q_d[plant::kLink];
    link_sum_e2_ += e * e;
    ++link_n_;
  }

  if (s.t <= pitch_window_ + slack) {
    const double e = s.q[plant::kPitch] - s.q_d[plant::kPitch];
    if (pitch_sign_ == 0) {
      if (e != 0.0) pitch_sign_ = e > 0.0 ? 1 : -1;
    }
    if (pitch_sign_ != 0) {
      const double along = pitch_sign_ * e;  // > 0 in the first lobe
      if (!pitch_crossed_ && along < 0.0) pitch_crossed_ = true;
      if (!pitch_crossed_)
        pitch_peak1_ = std::max(pitch_peak1_, along);
      else
        pitch_peak2_ = std::max(pitch_peak2_, -along);
    }
  }
}

RunMetrics MetricsAccumulator::result() const {
  RunMetrics m = m_;
  m.samples = n_;
  for (int i = 0; i < plant::kDof; ++i) {
    AxisMetrics& a = m.axes[i];
    if (n_ > 0) {
      a.rmse = std::sqrt(sum_e2_[i] / static_cast<double>(n_));
      a.overshoot = std::max(0.0, q_max_[i] - qd_max_[i]) + std::max(0.0, qd_min_[i] - q_min_[i]);
    }
  }
  m.link_rmse_after_switch =
      link_n_ > 0 ? std::sqrt(link_sum_e2_ / static_cast<double>(link_n_)) : 0.0;
  m.pitch_first_peak = pitch_sign_ * pitch_peak1_;
  m.pitch_second_peak = -pitch_sign_ * pitch_peak2_;
  m.pitch_peak_ratio = pitch_peak1_ > 0.0 ? pitch_peak2_ / pitch_peak1_ : 0.0;
  return m;
}

namespace {
std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}
}  // namespace

std::vector<ClaimResult> evaluateClaims(const RunMetrics& mpc, const RunMetrics& rmpf,
                                        const ClaimThresholds& th) {
  std::vector<ClaimResult> claims;

  ClaimResult c1;
  c1.id = "link_tracks_under_switched_disturbance";
  c1.text =
      "when the applied external disturbance considered for coupled manipulator is switched "
      "over to the other kind of disturbance signal shown in Fig. 6, the MPC is not capable to "
      "follow the rest of the desired link path shown in Fig. 7-A1. [...] while the proposed "
      "controller RMPF is operated, the tracking duty is literally provided by this controller "
      "and there is no divergence shown in Fig. 8-A2";
  c1.criterion = "rmpf.link_rmse_after_switch <= " + fmt(th.c1_rmpf_link_rmse_max) +
                 " rad AND mpc.link_rmse_after_switch >= " + fmt(th.c1_mpc_link_rmse_min) +
                 " rad";
  c1.reproduced = rmpf.link_rmse_after_switch <= th.c1_rmpf_link_rmse_max &&
                  mpc.link_rmse_after_switch >= th.c1_mpc_link_rmse_min;
  c1.numbers = {{"mpc.link_rmse_after_switch", mpc.link_rmse_after_switch},
                {"rmpf.link_rmse_after_switch", rmpf.link_rmse_after_switch},
                {"rmpf_max", th.c1_rmpf_link_rmse_max},
                {"mpc_min", th.c1_mpc_link_rmse_min}};
  claims.push_back(std::move(c1));

  ClaimResult c2;
  c2.id = "pitch_damping";
  c2.text =
      "concerning the pitch motion of UVMS, the control response for the proposed controller "
      "is much more applicable than MPC. The RMPF response is critically damped and all the "
      "under damping symptoms observed in MPC response are removed.";
  c2.criterion = "rmpf.pitch_peak_ratio <= " + fmt(th.c2_rmpf_peak_ratio_max) +
                 " (critically damped) AND mpc.pitch_peak_ratio > " +
                 fmt(th.c2_mpc_peak_ratio_min) + " (underdamped)";
  c2.reproduced = rmpf.pitch_peak_ratio <= th.c2_rmpf_peak_ratio_max &&
                  mpc.pitch_peak_ratio > th.c2_mpc_peak_ratio_min;
  c2.numbers = {{"mpc.pitch_peak_ratio", mpc.pitch_peak_ratio},
                {"rmpf.pitch_peak_ratio", rmpf.pitch_peak_ratio},
                {"mpc.pitch_first_peak", mpc.pitch_first_peak},
                {"rmpf.pitch_first_peak", rmpf.pitch_first_peak},
                {"rmpf_max", th.c2_rmpf_peak_ratio_max},
                {"mpc_min", th.c2_mpc_peak_ratio_min}};
  claims.push_back(std::move(c2));
  return claims;
}

}  // namespace uvms::sim
