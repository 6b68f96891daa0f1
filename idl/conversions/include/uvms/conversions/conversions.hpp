#pragma once
/// @file The one place IDL samples meet the Eigen cores. Every conversion copies
/// fixed-size data and allocates nothing.
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

#include <uvms/control/rmpf.hpp>
#include <uvms/control/types.hpp>
#include <uvms/plant/model.hpp>

#include "uvms.h"

namespace uvms::conversions {

using plant::Vec4;

/// Identity of one sample in the loop: which vehicle, which step k, simulation time [s].
struct Stamp {
  std::uint32_t vehicle_id = 1;
  std::uint64_t step = 0;
  double t = 0.0;
};

/// Vec4 (size 4, [X, Z, pitch, link]) <-> IDL double[4].
inline void toArray(const Vec4& v, std::array<double, 4>& out) {
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = v(i);
}
inline Vec4 toVec4(const std::array<double, 4>& a) { return Vec4(a[0], a[1], a[2], a[3]); }

/// Stamp of any IDL sample that carries vehicle_id, step and t.
template <class Sample>
Stamp stampOf(const Sample& s) {
  return Stamp{s.vehicle_id(), s.step(), s.t()};
}

/// plant::State (q [m, m, rad, rad], qd) <-> PlantState.
void toIdl(const plant::State& x, const Stamp& stamp, ::uvms::PlantState& out);
void fromIdl(const ::uvms::PlantState& in, plant::State& out);
/// control::Actuation (what acted over the step that ended in the state) <-> PlantState.
void toIdl(const control::Actuation& a, ::uvms::PlantState& out);
void fromIdl(const ::uvms::PlantState& in, control::Actuation& out);

/// control::Reference (q, qd, qdd) <-> Reference.
void toIdl(const control::Reference& r, const Stamp& stamp, ::uvms::Reference& out);
void fromIdl(const ::uvms::Reference& in, control::Reference& out);

/// rmpf::Compensation plus the weight the compensator assumed <-> Compensation.
void toIdl(const rmpf::Compensation& c, double weight, const Stamp& stamp, ::uvms::Compensation& out);
void fromIdl(const ::uvms::Compensation& in, rmpf::Compensation& out);

/// Controller output -> ActuatorCommand (tau, tau_mpc, weight; mode and source service).
void toIdl(const rmpf::ControlOutput& o, ::uvms::Mode mode, std::string_view source, const Stamp& stamp,
           ::uvms::ActuatorCommand& out);
/// Applied command tau [N, N, N m, N m] of an ActuatorCommand.
inline Vec4 commandTau(const ::uvms::ActuatorCommand& c) { return toVec4(c.tau()); }

/// External force [N, N, N m, N m] held over a step, with the number of active sources.
void toIdl(const Vec4& force, std::uint32_t active, const Stamp& stamp, ::uvms::DisturbanceApplied& out);
inline Vec4 disturbanceForce(const ::uvms::DisturbanceApplied& d) { return toVec4(d.force()); }

/// "mpc", "rmpf", "hold" <-> Mode (case-sensitive; false for an unknown name).
const char* toString(::uvms::Mode mode);
bool modeFromString(std::string_view name, ::uvms::Mode& out);

}  // namespace uvms::conversions
