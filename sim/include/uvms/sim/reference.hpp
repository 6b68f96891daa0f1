#pragma once
/// @file Per-axis reference generators with analytic q_d, qd_d, qdd_d (paper Sec. V).
#include <array>
#include <string>
#include <string_view>

#include <uvms/control/types.hpp>

namespace uvms::sim {

using plant::kDof;
using plant::Vec4;

enum class ReferenceKind {
  kConstant,  ///< offset
  kSine,      ///< amplitude sin(omega t + phase) + offset
  kCosine,    ///< amplitude cos(omega t + phase) + offset
  kExpRise,   ///< amplitude (1 - exp(-t / time_constant)) + offset
};

/// One axis of the desired trajectory. Units follow the axis: [m] for X, Z, [rad] for
/// pitch and link.
struct AxisReference {
  ReferenceKind kind = ReferenceKind::kConstant;
  double amplitude = 0.0;      ///< axis units
  double omega = 0.0;          ///< angular frequency [rad/s] (sine, cosine)
  double phase = 0.0;          ///< [rad] (sine, cosine)
  double offset = 0.0;         ///< axis units
  double time_constant = 1.0;  ///< T [s] > 0 (exp_rise)

  /// q_d(t), qd_d(t), qdd_d(t) of this axis.
  void evaluate(double t, double& q, double& qd, double& qdd) const;
};

/// The four axes, order [X, Z, pitch, link].
struct ReferenceSpec {
  std::array<AxisReference, kDof> axes;

  /// Fills r (size-4 q, qd, qdd, generalised coordinates) at time t [s]. Allocates nothing.
  void evaluate(double t, control::Reference& r) const;
  /// The paper's trajectory: X = sin(pi t/5), Z = cos(pi t/5), pitch = link = pi(1 - e^(-t/2)).
  static ReferenceSpec paper();
};

const char* referenceKindName(ReferenceKind kind);
/// false when name is not one of constant, sine, cosine, exp_rise.
bool parseReferenceKind(std::string_view name, ReferenceKind& kind);
/// Empty when valid, else "<field>: <what is allowed> (got <value>)".
std::string validate(const AxisReference& axis);

}  // namespace uvms::sim
