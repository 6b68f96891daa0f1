#include <uvms/sim/scenario.hpp>

#include <cmath>

namespace uvms::sim {

const char* modeName(Mode mode) { return mode == Mode::kMpc ? "mpc" : "rmpf"; }

bool parseMode(std::string_view name, Mode& mode) {
  if (name == "mpc") {
    mode = Mode::kMpc;
    return true;
  }
  if (name == "rmpf") {
    mode = Mode::kRmpf;
    return true;
  }
  return false;
}

long Scenario::steps() const { return std::lround(duration / dt); }

std::string Scenario::buildSchedule(DisturbanceSchedule& schedule) const {
  schedule.clearAll();
  for (const auto& d : disturbances) {
    std::string err = schedule.add(d);
    if (!err.empty()) return "disturbance \"" + d.id + "\": " + err;
  }
  return {};
}

Scenario scaledVariant(const Scenario& base, double disturbance_scale, double nominal_scale) {
  Scenario s = base;
  for (auto& d : s.disturbances) {
    d.amplitude *= disturbance_scale;
    d.offset *= disturbance_scale;
  }
  plant::Params& p = s.controller.nominal.params;
  p.vehicle_mass *= nominal_scale;
  p.vehicle_inertia *= nominal_scale;
  p.vehicle_displaced_mass *= nominal_scale;
  p.link_mass *= nominal_scale;
  p.link_displaced_mass *= nominal_scale;
  p.added_mass *= nominal_scale;
  p.drag *= nominal_scale;
  return s;
}

}  // namespace uvms::sim
