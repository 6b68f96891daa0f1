#include <uvms/conversions/conversions.hpp>

#include <string>

namespace uvms::conversions {

namespace {
template <class Sample>
void setStamp(const Stamp& stamp, Sample& out) {
  out.vehicle_id(stamp.vehicle_id);
  out.step(stamp.step);
  out.t(stamp.t);
}
}  // namespace

void toIdl(const plant::State& x, const Stamp& stamp, ::uvms::PlantState& out) {
  setStamp(stamp, out);
  toArray(x.q, out.q());
  toArray(x.qd, out.qd());
}

void fromIdl(const ::uvms::PlantState& in, plant::State& out) {
  out.q = toVec4(in.q());
  out.qd = toVec4(in.qd());
}

void toIdl(const control::Actuation& a, ::uvms::PlantState& out) {
  toArray(a.applied, out.tau_applied());
  toArray(a.withheld, out.tau_withheld());
  out.held(a.held);
}

void fromIdl(const ::uvms::PlantState& in, control::Actuation& out) {
  out.applied = toVec4(in.tau_applied());
  out.withheld = toVec4(in.tau_withheld());
  out.held = in.held();
}

void toIdl(const control::Reference& r, const Stamp& stamp, ::uvms::Reference& out) {
  setStamp(stamp, out);
  toArray(r.q, out.q());
  toArray(r.qd, out.qd());
  toArray(r.qdd, out.qdd());
}

void fromIdl(const ::uvms::Reference& in, control::Reference& out) {
  out.q = toVec4(in.q());
  out.qd = toVec4(in.qd());
  out.qdd = toVec4(in.qdd());
}

void toIdl(const rmpf::Compensation& c, double weight, const Stamp& stamp,
            ::uvms::Compensation& out) {
  setStamp(stamp, out);
  toArray(c.delta_est, out.delta_est());
  toArray(c.rho, out.rho());
  toArray(c.u_fuzzy, out.u_fuzzy());
  toArray(c.total, out.total());
  out.weight(weight);
}

void fromIdl(const ::uvms::Compensation& in, rmpf::Compensation& out) {
  out.delta_est = toVec4(in.delta_est());
  out.rho = toVec4(in.rho());
  out.u_fuzzy = toVec4(in.u_fuzzy());
  out.total = toVec4(in.total());
}

void toIdl(const rmpf::ControlOutput& o, ::uvms::Mode mode, std::string_view source,
            const Stamp& stamp, ::uvms::ActuatorCommand& out) {
  setStamp(stamp, out);
  toArray(o.tau, out.tau());
  toArray(o.tau_mpc, out.tau_mpc());
  out.mode(mode);
  out.weight(o.weight);
  // fixed_string<32> truncates longer names; service names are short by convention.
  out.source(std::string(source).c_str());
}

void toIdl(const Vec4& force, std::uint32_t active, const Stamp& stamp,
            ::uvms::DisturbanceApplied& out) {
  setStamp(stamp, out);
  toArray(force, out.force());
  out.active(active);
}

const char* toString(::uvms::Mode mode) {
  switch (mode) {
    case ::uvms::MODE_MPC: return "mpc";
    case ::uvms::MODE_RMPF: return "rmpf";
    case ::uvms::MODE_HOLD: return "hold";
  }
  return "unknown";
}

bool modeFromString(std::string_view name, ::uvms::Mode& out) {
  if (name == "mpc") out = ::uvms::MODE_MPC;
  else if (name == "rmpf") out = ::uvms::MODE_RMPF;
  else if (name == "hold") out = ::uvms::MODE_HOLD;
  else return false;
  return true;
}

}  // namespace uvms::conversions
