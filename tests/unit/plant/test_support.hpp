#pragma once
// Deterministic random states and finite-difference helpers shared by the plant tests.
#include <cmath>
#include <random>
#include <type_traits>

#include "uvms/plant/model.hpp"

namespace uvms::plant::test {

inline constexpr double kPi = 3.14159265358979323846;

/// Fixed-seed generator of configurations, velocities and link masses.
class Sampler {
 public:
  explicit Sampler(unsigned seed) : rng_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

  /// q: X, Z in [-5, 5] m; pitch, link in [-pi, pi] rad.
  Vec4 configuration() {
    Vec4 q;
    q << uniform(-5, 5), uniform(-5, 5), uniform(-kPi, kPi), uniform(-kPi, kPi);
    return q;
  }
  /// Vector with entries uniform in [-scale, scale] (velocities m/s, rad/s or accelerations).
  Vec4 vector(double scale) {
    Vec4 v;
    for (int i = 0; i < kDof; ++i) v[i] = uniform(-scale, scale);
    return v;
  }
  /// Link mass within the paper's m0 +- A range [kg].
  double linkMass() { return uniform(10.0, 30.0); }

 private:
  std::mt19937_64 rng_;
};

/// 5-point central difference of a scalar function f(x) at x = 0, step h: O(h^4).
/// Works for any f whose result supports +, - and division by a double (scalars, Eigen).
template <class F>
auto derivative5(F&& f, double h) {
  // Evaluate into a concrete type so no Eigen expression outlives its temporaries.
  using R = std::decay_t<decltype(f(h))>;
  const R d = (f(-2.0 * h) - 8.0 * f(-h) + 8.0 * f(h) - f(2.0 * h)) / (12.0 * h);
  return d;
}

inline Vec4 unit(int i) { return Vec4::Unit(i); }

}  // namespace uvms::plant::test
