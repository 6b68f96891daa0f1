#pragma once
/// @file The one place IDL structs meet the Eigen cores. All conversions copy fixed-size
/// data and allocate nothing.
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

#include <uvms/control/rmpf.hpp>
#include <uvms/control/types.hpp>
#include <uvms/plant/model.hpp>

#include "uvms.h"

namespace uvms::dds {

using plant::Vec4;

/// Identity of one sample in the loop: which vehicle, which step k, simulation time [s].
struct Stamp {
  std::uint32_t vehicle_id = 1;
  std::uint64_t step = 0;
  double t = 0.0;
};

/// Vec4 (size 4, [X, Z, pitch, link]) <-> IDL double[4].
inline void to_array(const Vec4& v, std::array<double, 4>& out) {
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = v(i);
}
inline Vec4 to_vec4(const std::array<double, 4>& a) { return Vec4(a[0], a[1], a[2], a[3]); }

/// Stamp of any IDL sample that carries vehicle_id, step and t.
template <class Sample>
Stamp stamp_of(const Sample& s) {
  return Stamp{s.vehicle_id(), s.step(), s.t()};
}

/// plant::State (q [m, m, rad, rad], qd) <-> PlantState.
void to_idl(const plant::State& x, const Stamp& stamp, ::uvms::PlantState& out);
void from_idl(const ::uvms::PlantState& in, plant::State& out);
/// control::Actuation (what acted over the step that ended in the state) <-> PlantState.
void to_idl(const control::Actuation& a, ::uvms::PlantState& out);
void from_idl(const ::uvms::PlantState& in, control::Actuation& out);

/// control::Reference (q, qd, qdd) <-> Reference.
void to_idl(const control::Reference& r, const Stamp& stamp, ::uvms::Reference& out);
void from_idl(const ::uvms::Reference& in, control::Reference& out);
/// True when q, qd and qdd are all finite (a consumer drops any other Reference, counted).
inline bool all_finite(const ::uvms::Reference& r) {
  return to_vec4(r.q()).allFinite() && to_vec4(r.qd()).allFinite() && to_vec4(r.qdd()).allFinite();
}

/// rmpf::Compensation plus the weight the compensator assumed <-> Compensation.
void to_idl(const rmpf::Compensation& c, double weight, const Stamp& stamp,
            ::uvms::Compensation& out);
void from_idl(const ::uvms::Compensation& in, rmpf::Compensation& out);
/// True when every array and the weight are finite (mpc drops any other Compensation).
inline bool all_finite(const ::uvms::Compensation& c) {
  return to_vec4(c.delta_est()).allFinite() && to_vec4(c.rho()).allFinite() &&
         to_vec4(c.u_fuzzy()).allFinite() && to_vec4(c.total()).allFinite() &&
         std::isfinite(c.weight());
}

/// Controller output -> ActuatorCommand (tau, tau_mpc, weight; mode and source service).
void to_idl(const rmpf::ControlOutput& o, ::uvms::Mode mode, std::string_view source,
            const Stamp& stamp, ::uvms::ActuatorCommand& out);
/// Applied command tau [N, N, N m, N m] of an ActuatorCommand.
inline Vec4 command_tau(const ::uvms::ActuatorCommand& c) { return to_vec4(c.tau()); }

/// External force [N, N, N m, N m] held over a step, with the number of active sources.
void to_idl(const Vec4& force, std::uint32_t active, const Stamp& stamp,
            ::uvms::DisturbanceApplied& out);
inline Vec4 disturbance_force(const ::uvms::DisturbanceApplied& d) { return to_vec4(d.force()); }

/// "mpc", "rmpf", "hold" <-> Mode (case-sensitive; false for an unknown name).
const char* to_string(::uvms::Mode mode);
bool mode_from_string(std::string_view name, ::uvms::Mode& out);

}  // namespace uvms::dds
