#include <uvms/sim/metrics.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace uvms::sim {

void DampingFit::add(double e, double ed) {
  if (n_ >= 2) {
    // e'' at the previous sample by central differences, fitted with that sample's e, e'.
    const double f = (ed - ed_prev2_) / (2.0 * dt_);
    s_ee_ += e_prev_ * e_prev_;
    s_edd_ += ed_prev_ * ed_prev_;
    s_eed_ += e_prev_ * ed_prev_;
    s_fe_ += f * e_prev_;
    s_fed_ += f * ed_prev_;
  }
  ed_prev2_ = ed_prev_;
  e_prev_ = e;
  ed_prev_ = ed;
  ++n_;
}

bool DampingFit::result(double& zeta, double& omega) const {
  const double det = s_edd_ * s_ee_ - s_eed_ * s_eed_;
  if (n_ < 4 || !(det > 1e-12 * s_edd_ * s_ee_) || !std::isfinite(det)) return false;
  const double a1 = -(s_fed_ * s_ee_ - s_fe_ * s_eed_) / det;
  const double a0 = -(s_edd_ * s_fe_ - s_eed_ * s_fed_) / det;
  if (!(a0 > 0.0) || !std::isfinite(a1)) return false;
  omega = std::sqrt(a0);
  zeta = a1 / (2.0 * omega);
  return true;
}

ReversalMeter::ReversalMeter(double travel, double band_fraction)
    : travel_(travel), band_(band_fraction * std::abs(travel)) {}

void ReversalMeter::add(double e) {
  if (travel_ != 0.0) lead_ = std::max(lead_, (travel_ > 0.0 ? e : -e));
  const int side = e > band_ ? 1 : (e < -band_ ? -1 : 0);
  if (side != 0) {
    if (side_ != 0 && side != side_) ++reversals_;
    side_ = side;
  }
}

double ReversalMeter::overshoot() const {
  return travel_ != 0.0 ? lead_ / std::abs(travel_) : 0.0;
}

MetricsWindows metricsWindows(const Scenario& scenario) {
  MetricsWindows w;
  w.dt = scenario.dt;
  w.link_switch_time = scenario.link_switch_time;
  w.damping_window = scenario.pitch_window;
  control::Reference r0, r1;
  scenario.reference.evaluate(0.0, r0);
  scenario.reference.evaluate(scenario.pitch_window, r1);
  w.travel = r1.q - r0.q;
  w.band_fraction = scenario.claims.c2_band;
  w.actuator_limit = scenario.safety.actuator_limit;
  return w;
}

MetricsAccumulator::MetricsAccumulator(const MetricsWindows& windows)
    : w_(windows),
      fits_{DampingFit(windows.dt), DampingFit(windows.dt), DampingFit(windows.dt),
            DampingFit(windows.dt)},
      pitch_(windows.travel[plant::kPitch], windows.band_fraction) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  q_max_.fill(-inf);
  qd_max_.fill(-inf);
  q_min_.fill(inf);
  qd_min_.fill(inf);
}

void MetricsAccumulator::consume(const Sample& s) {
  // Window edges compare with half a step of slack so t_k = k dt lands where intended.
  const double slack = 0.5 * w_.dt;
  const bool in_damping_window = s.t <= w_.damping_window + slack;
  for (int i = 0; i < plant::kDof; ++i) {
    AxisMetrics& a = m_.axes[i];
    const double e = s.q[i] - s.q_d[i];
    const double ae = std::abs(e);
    sum_e2_[i] += e * e;
    a.iae += ae * w_.dt;
    a.itae += s.t * ae * w_.dt;
    a.max_abs_error = std::max(a.max_abs_error, ae);
    q_max_[i] = std::max(q_max_[i], s.q[i]);
    q_min_[i] = std::min(q_min_[i], s.q[i]);
    qd_max_[i] = std::max(qd_max_[i], s.q_d[i]);
    qd_min_[i] = std::min(qd_min_[i], s.q_d[i]);
    a.energy += s.tau_applied[i] * s.tau_applied[i] * w_.dt;
    if (n_ > 0) a.total_variation += std::abs(s.tau_applied[i] - tau_prev_[i]);
    a.peak_command = std::max(a.peak_command, std::abs(s.tau[i]));
    if (std::abs(s.tau[i]) > w_.actuator_limit[i]) a.saturated_time += w_.dt;
    if (in_damping_window) fits_[static_cast<std::size_t>(i)].add(e, s.qd[i] - s.qd_d[i]);
  }
  tau_prev_ = s.tau_applied;
  ++n_;

  if (s.t >= w_.link_switch_time - slack) {
    const double e = s.q[plant::kLink] - s.q_d[plant::kLink];
    link_sum_e2_ += e * e;
    ++link_n_;
  }
  if (in_damping_window) pitch_.add(s.q[plant::kPitch] - s.q_d[plant::kPitch]);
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
    a.damping_identified =
        fits_[static_cast<std::size_t>(i)].result(a.damping_ratio, a.natural_frequency);
  }
  m.link_rmse_after_switch =
      link_n_ > 0 ? std::sqrt(link_sum_e2_ / static_cast<double>(link_n_)) : 0.0;
  m.pitch.travel = pitch_.travel();
  m.pitch.band = pitch_.band();
  m.pitch.overshoot = pitch_.overshoot();
  m.pitch.reversals = pitch_.reversals();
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
  const double band = th.c2_band;
  c2.criterion = "rmpf: pitch reversals == 0 AND pitch overshoot <= " + fmt(band) +
                 " (critically damped or slower); mpc: pitch reversals >= 1 OR pitch overshoot > " +
                 fmt(band) + " (underdamped); band and overshoot relative to the pitch travel";
  const bool rmpf_damped = rmpf.pitch.reversals == 0 && rmpf.pitch.overshoot <= band;
  const bool mpc_underdamped = mpc.pitch.reversals >= 1 || mpc.pitch.overshoot > band;
  c2.reproduced = rmpf_damped && mpc_underdamped;
  c2.numbers = {{"mpc.pitch_reversals", static_cast<double>(mpc.pitch.reversals)},
                {"rmpf.pitch_reversals", static_cast<double>(rmpf.pitch.reversals)},
                {"mpc.pitch_overshoot", mpc.pitch.overshoot},
                {"rmpf.pitch_overshoot", rmpf.pitch.overshoot},
                {"band", band},
                {"pitch_travel", rmpf.pitch.travel}};
  auto zeta = [&](const char* name, const RunMetrics& m) {
    const AxisMetrics& a = m.axes[plant::kPitch];
    if (a.damping_identified) c2.numbers.emplace_back(name, a.damping_ratio);
  };
  zeta("mpc.pitch_damping_ratio", mpc);
  zeta("rmpf.pitch_damping_ratio", rmpf);
  claims.push_back(std::move(c2));
  return claims;
}

}  // namespace uvms::sim
