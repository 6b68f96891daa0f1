#pragma once
/// @file Estimator gain design from a bandwidth, and the sampled-loop check (docs/control.md
/// §5). Per axis, with the nominal loop decoupled by M^, the error-plus-estimate loop is
///   e'' + K2 e' + K1 e = a - a^,   a^' = g (b z_e + c z_ed)
/// (a = M^-1 delta, b and c from psi of eq. 36), characteristic polynomial
///   s^3 + K2 s^2 + (K1 + g c) s + g b.
#include <array>
#include <complex>

#include <uvms/control/types.hpp>

namespace uvms::estimator {

using control::Vec4;

/// One axis' loop: the MPC gains and psi's lower-row entries b (on e) and c (on ed).
struct AxisLoop {
  double k1 = 0.0;
  double k2 = 0.0;
  double b = 0.0;
  double c = 0.0;
};

/// b and c of axis i for phi = diag(phi_e, phi_ed): b = phi_e / (2 K1),
/// c = (phi_e / K1 + phi_ed) / (2 K2) (docs/control.md §2).
AxisLoop axisLoop(double k1, double k2, double phi_e, double phi_ed);

/// Roots of s^3 + K2 s^2 + (K1 + g c) s + g b.
std::array<std::complex<double>, 3> continuousPoles(const AxisLoop& loop, double gain);

/// |T(jw)|, T = a^/a = g (c s + b) / (s^3 + K2 s^2 + (K1 + g c) s + g b): how much of a
/// perturbation at w [rad/s] the estimate follows.
double estimateGain(const AxisLoop& loop, double gain, double w);

/// |1 - T(jw)|: the share of a perturbation at w the loop leaves uncancelled, which is also
/// RMPF's tracking error over MPC's at that frequency.
double residualShare(const AxisLoop& loop, double gain, double w);

/// Where the estimate stops helping: below `crossover` RMPF's error is smaller than MPC's;
/// above it, larger, at most `peak` times (at `peak_frequency`) before both fall off (Bode's
/// sensitivity integral: the attenuation below is paid for above).
struct Rejection {
  double crossover = 0.0;       ///< [rad/s]
  double peak = 0.0;            ///< max |1 - T|
  double peak_frequency = 0.0;  ///< [rad/s]
};
Rejection rejection(const AxisLoop& loop, double gain);

/// The estimator bandwidth [rad/s]: the highest w with |T(jw)| >= 1/sqrt(2).
double bandwidthOf(const AxisLoop& loop, double gain);

/// The gain g [s^-3] whose bandwidth is `bandwidth` [rad/s] (> 0). Throws
/// std::invalid_argument for a bandwidth out of (0, 1e6] or one no gain gives (the bandwidth
/// jumps where the estimate overtakes the MPC loop; the message names the jump).
double gainForBandwidth(const AxisLoop& loop, double bandwidth);

/// Stability margins of the whole axis loop (MPC + estimate), broken at the plant input:
/// L(s) = (K2 s^2 + (K1 + g c) s + g b) / s^3. The phase margin at the crossover and the
/// delay margin (the smallest input delay that destabilises the loop, PM / crossover).
struct LoopMargins {
  double crossover = 0.0;     ///< [rad/s] |L(j w)| = 1
  double phase_margin = 0.0;  ///< [rad]
  double delay_margin = 0.0;  ///< [s]
  double damping_ratio = 0.0; ///< of the least damped pole pair (1 when all poles are real)
};
LoopMargins loopMargins(const AxisLoop& loop, double gain);

/// The largest bandwidth [rad/s] whose loop keeps a delay margin of at least `delay` [s].
double delayLimitedBandwidth(const AxisLoop& loop, double delay);

/// The loop as the controller runs it at period dt: the plant integrates a constant command
/// over the step (exact for e'' = const, as RK4 is), the estimate takes one explicit Euler
/// step per period.
struct SampledLoop {
  double spectral_radius = 0.0;  ///< < 1: stable
  /// min over the three modes of Re(s_d) / Re(s_c), s_d = ln(z)/dt of a sampled eigenvalue z
  /// and s_c the nearest continuous pole: how much of its decay rate each mode keeps.
  double retained_decay = 0.0;
};
SampledLoop sampledLoop(const AxisLoop& loop, double gain, double dt);

/// Sampling rule of the design: every mode keeps at least half its continuous decay rate.
inline constexpr double kMinRetainedDecay = 0.5;

/// The largest bandwidth [rad/s] the sampling rule admits at dt, and the largest that is
/// stable at all (both by bisection on the gain).
struct SamplingLimits {
  double rule_bandwidth = 0.0;
  double stable_bandwidth = 0.0;
};
SamplingLimits samplingLimits(const AxisLoop& loop, double dt);

}  // namespace uvms::estimator
