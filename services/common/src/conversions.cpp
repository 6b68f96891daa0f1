#include <uvms/dds/conversions.hpp>

#include <string>

namespace uvms::dds {

namespace {
template <class Sample>
void set_stamp(const Stamp& stamp, Sample& out) {
  out.vehicle_id(stamp.vehicle_id);
  out.step(stamp.step);
  out.t(stamp.t);
}
}  // namespace

void to_idl(const plant::State& x, const Stamp& stamp, ::uvms::PlantState& out) {
  set_stamp(stamp, out);
  to_array(x.q, out.q());
  to_array(x.qd, out.qd());
}

void from_idl(const ::uvms::PlantState& in, plant::State& out) {
  out.q = to_vec4(in.q());
  out.qd = to_vec4(in.qd());
}

void to_idl(const control::Actuation& a, ::uvms::PlantState& out) {
  to_array(a.applied, out.tau_applied());
  to_array(a.withheld, out.tau_withheld());
  out.held(a.held);
}

void from_idl(const ::uvms::PlantState& in, control::Actuation& out) {
  out.applied = to_vec4(in.tau_applied());
  out.withheld = to_vec4(in.tau_withheld());
  out.held = in.held();
}

void to_idl(const control::Reference& r, const Stamp& stamp, ::uvms::Reference& out) {
  set_stamp(stamp, out);
  to_array(r.q, out.q());
  to_array(r.qd, out.qd());
  to_array(r.qdd, out.qdd());
}

void from_idl(const ::uvms::Reference& in, control::Reference& out) {
  out.q = to_vec4(in.q());
  out.qd = to_vec4(in.qd());
  out.qdd = to_vec4(in.qdd());
}

void to_idl(const rmpf::Compensation& c, double weight, const Stamp& stamp,
            ::uvms::Compensation& out) {
  set_stamp(stamp, out);
  to_array(c.delta_est, out.delta_est());
  to_array(c.rho, out.rho());
  to_array(c.u_fuzzy, out.u_fuzzy());
  to_array(c.total, out.total());
  out.weight(weight);
}

void from_idl(const ::uvms::Compensation& in, rmpf::Compensation& out) {
  out.delta_est = to_vec4(in.delta_est());
  out.rho = to_vec4(in.rho());
  out.u_fuzzy = to_vec4(in.u_fuzzy());
  out.total = to_vec4(in.total());
}

void to_idl(const rmpf::ControlOutput& o, ::uvms::Mode mode, std::string_view source,
            const Stamp& stamp, ::uvms::ActuatorCommand& out) {
  set_stamp(stamp, out);
  to_array(o.tau, out.tau());
  to_array(o.tau_mpc, out.tau_mpc());
  out.mode(mode);
  out.weight(o.weight);
  // fixed_string<32> truncates longer names; service names are short by convention.
  out.source(std::string(source).c_str());
}

void to_idl(const Vec4& force, std::uint32_t active, const Stamp& stamp,
            ::uvms::DisturbanceApplied& out) {
  set_stamp(stamp, out);
  to_array(force, out.force());
  out.active(active);
}

const char* to_string(::uvms::Mode mode) {
  switch (mode) {
    case ::uvms::MODE_MPC: return "mpc";
    case ::uvms::MODE_RMPF: return "rmpf";
    case ::uvms::MODE_HOLD: return "hold";
  }
  return "unknown";
}

bool mode_from_string(std::string_view name, ::uvms::Mode& out) {
  if (name == "mpc") out = ::uvms::MODE_MPC;
  else if (name == "rmpf") out = ::uvms::MODE_RMPF;
  else if (name == "hold") out = ::uvms::MODE_HOLD;
  else return false;
  return true;
}

}  // namespace uvms::dds
