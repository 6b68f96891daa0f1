#pragma once
/// @file `uvms-launch run --vehicles N`: N vehicles in one DDS domain, one set of services
/// per vehicle. Each vehicle is an ordinary `uvms-launch run` child (its own recorder, six
/// services, logs, stats and launch.json in DIR/vehicle-<id>/), all on the same domain and
/// told the fleet size (a longer bounded start-up wait). Each vehicle's streams live in its
/// own DDS partition, so its services never match another vehicle's endpoints.
#include <nlohmann/json.hpp>

#include "run.hpp"

namespace uvms::launch {

/// Runs config.vehicles vehicles with ids config.vehicle_id .. + vehicles - 1. Writes
/// DIR/launch.json (per vehicle: id, folder, exit code, wall time). Exit code: 0 when every
/// vehicle's run exited 0, else the first non-zero one in vehicle order.
int runVehicles(const RunConfig& config);

}  // namespace uvms::launch
