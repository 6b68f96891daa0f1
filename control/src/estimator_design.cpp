#include <uvms/control/estimator_design.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace uvms::estimator {

namespace {

using Complex = std::complex<double>;
constexpr double kHalfPower = 0.70710678118654752;
constexpr double kPi = 3.14159265358979323846;
// The gain range the bisections search [s^-3]: from an estimator that does nothing in a
// lifetime to one far past any sampling limit.
constexpr double kMinGain = 1e-9;
constexpr double kMaxGain = 1e12;

template <class Predicate>
double bisectLogGain(Predicate holds) {  // largest g in [kMinGain, kMaxGain] with holds(g)
  double lo = kMinGain, hi = kMaxGain;
  if (holds(hi)) return hi;
  for (int i = 0; i < 200 && hi / lo > 1.0 + 1e-12; ++i) {
    const double mid = std::sqrt(lo * hi);
    (holds(mid) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

AxisLoop axisLoop(double k1, double k2, double phi_e, double phi_ed) {
  AxisLoop l;
  l.k1 = k1;
  l.k2 = k2;
  l.b = phi_e / (2.0 * k1);
  l.c = (phi_e / k1 + phi_ed) / (2.0 * k2);
  return l;
}

std::array<Complex, 3> continuousPoles(const AxisLoop& l, double g) {
  Eigen::Matrix3d companion;
  companion << -l.k2, -(l.k1 + g * l.c), -g * l.b, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0;
  const Eigen::EigenSolver<Eigen::Matrix3d> es(companion, false);
  return {es.eigenvalues()(0), es.eigenvalues()(1), es.eigenvalues()(2)};
}

double estimateGain(const AxisLoop& l, double g, double w) {
  const Complex s(0.0, w);
  const Complex num = g * (l.c * s + l.b);
  const Complex den = s * s * s + l.k2 * s * s + (l.k1 + g * l.c) * s + g * l.b;
  return std::abs(num / den);
}

double residualShare(const AxisLoop& l, double g, double w) {
  const Complex s(0.0, w);
  const Complex n = s * s * s + l.k2 * s * s + l.k1 * s;
  return std::abs(n / (n + g * (l.c * s + l.b)));
}

Rejection rejection(const AxisLoop& l, double g) {
  Rejection r;
  bool crossed = false;
  for (double w = 1e-4; w < 1e6; w *= 1.002) {
    const double v = residualShare(l, g, w);
    if (!crossed && v >= 1.0) {
      r.crossover = w;
      crossed = true;
    }
    if (v > r.peak) {
      r.peak = v;
      r.peak_frequency = w;
    }
  }
  return r;
}

double bandwidthOf(const AxisLoop& l, double g) {
  // |T| -> g c / w^2 at high frequency and -> 1 at low: walk down a log grid from far above
  // to the first point that passes half power, then bisect between it and the one above.
  double above = 1e7;
  for (double w = above; w > 1e-6; w /= 1.05) {
    if (estimateGain(l, g, w) >= kHalfPower) {
      double lo = w, hi = above;
      for (int i = 0; i < 100; ++i) {
        const double mid = 0.5 * (lo + hi);
        (estimateGain(l, g, mid) >= kHalfPower ? lo : hi) = mid;
      }
      return lo;
    }
    above = w;
  }
  return 0.0;
}

double gainForBandwidth(const AxisLoop& l, double bandwidth) {
  if (!(bandwidth > 0.0 && bandwidth <= 1e6))
    throw std::invalid_argument("estimator bandwidth must be in (0, 1e6] rad/s (got " +
                                std::to_string(bandwidth) + ")");
  const double g = bisectLogGain([&](double x) { return bandwidthOf(l, x) <= bandwidth; });
  // Where the estimate overtakes the MPC loop, |T| has a shoulder at half power and the
  // bandwidth jumps (about 0.55 -> 2.6 rad/s for the paper's loop): no gain gives a value
  // inside the jump.
  const double below = bandwidthOf(l, g), above = bandwidthOf(l, g * (1.0 + 1e-9));
  if (std::abs(below - bandwidth) > 1e-3 * bandwidth) {
    std::ostringstream os;
    os.precision(3);
    os << "no estimator gain gives a bandwidth of " << bandwidth << " rad/s: it jumps from "
       << below << " to " << above << " rad/s as the estimate overtakes the MPC loop";
    throw std::invalid_argument(os.str());
  }
  return g;
}

LoopMargins loopMargins(const AxisLoop& l, double g) {
  auto L = [&](double w) {
    const Complex s(0.0, w);
    return (l.k2 * s * s + (l.k1 + g * l.c) * s + g * l.b) / (s * s * s);
  };
  // |L| falls monotonically (type 3 over second order): bisect |L| = 1 on a log scale.
  double lo = 1e-6, hi = 1e7;
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (std::abs(L(mid)) > 1.0 ? lo : hi) = mid;
  }
  LoopMargins m;
  m.crossover = lo;
  m.phase_margin = kPi + std::arg(L(lo));
  m.delay_margin = m.phase_margin / lo;
  m.damping_ratio = 1.0;
  for (const Complex& p : continuousPoles(l, g))
    if (std::abs(p.imag()) > 1e-12) m.damping_ratio = std::min(m.damping_ratio, -p.real() / std::abs(p));
  return m;
}

double delayLimitedBandwidth(const AxisLoop& l, double delay) {
  return bandwidthOf(
      l, bisectLogGain([&](double g) { return loopMargins(l, g).delay_margin >= delay; }));
}

SampledLoop sampledLoop(const AxisLoop& l, double g, double dt) {
  const double h2 = 0.5 * dt * dt;
  Eigen::Matrix3d a;
  a << 1.0 - l.k1 * h2, dt - l.k2 * h2, -h2,  //
      -l.k1 * dt, 1.0 - l.k2 * dt, -dt,      //
      g * l.b * dt, g * l.c * dt, 1.0;
  const Eigen::EigenSolver<Eigen::Matrix3d> es(a, false);
  const auto poles = continuousPoles(l, g);
  std::array<Complex, 3> sd{};
  SampledLoop out;
  for (int i = 0; i < 3; ++i) {
    const Complex z = es.eigenvalues()(i);
    out.spectral_radius = std::max(out.spectral_radius, std::abs(z));
    sd[static_cast<std::size_t>(i)] = std::log(z) / dt;
  }
  // Pair sampled and continuous modes by the assignment of least total distance.
  std::array<int, 3> perm{0, 1, 2}, best = perm;
  double best_cost = std::numeric_limits<double>::infinity();
  do {
    double cost = 0.0;
    for (std::size_t j = 0; j < 3; ++j) cost += std::abs(sd[perm[j]] - poles[j]);
    if (cost < best_cost) {
      best_cost = cost;
      best = perm;
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  out.retained_decay = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < 3; ++j)
    out.retained_decay = std::min(out.retained_decay, sd[best[j]].real() / poles[j].real());
  return out;
}

SamplingLimits samplingLimits(const AxisLoop& l, double dt) {
  SamplingLimits out;
  const double g_rule = bisectLogGain(
      [&](double g) { return sampledLoop(l, g, dt).retained_decay >= kMinRetainedDecay; });
  const double g_stable =
      bisectLogGain([&](double g) { return sampledLoop(l, g, dt).spectral_radius < 1.0; });
  out.rule_bandwidth = bandwidthOf(l, g_rule);
  out.stable_bandwidth = bandwidthOf(l, g_stable);
  return out;
}

}  // namespace uvms::estimator
