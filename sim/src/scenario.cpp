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


}  // namespace uvms::sim
