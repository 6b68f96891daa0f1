#pragma once
/// @file The one check of a DisturbanceRequest (ADD) against the injector's limits, shared by
/// the injector (service-side: any participant may publish requests) and `uvmsctl inject`
/// (client-side: bad input never reaches the system). Pure: no DDS entity, no state.
#include <cstdint>
#include <limits>
#include <string>

#include <uvms/sim/disturbance.hpp>

#include "uvms.h"

namespace uvms::disturbance {

/// What the injector accepts. Published in DisturbanceList so a tool checks with the same
/// numbers the running injector uses (its --max-amplitude and the scenario's dt).
struct DisturbanceLimits {
  double max_amplitude = std::numeric_limits<double>::infinity();     ///< |amplitude|, |offset|
  double max_frequency_hz = std::numeric_limits<double>::infinity();  ///< 1 / (2 dt)
  std::uint32_t max_entries = 32;  ///< DisturbanceList holds at most this many
};

/// Largest number of disturbances one injector holds (the bound of DisturbanceList.entries).
inline constexpr std::uint32_t kMaxDisturbances = 32;

/// Limits of an injector with this amplitude bound and control step dt [s].
DisturbanceLimits limitsFor(double max_amplitude, double dt);

/// Empty when the ADD request's parameters are valid under limits; otherwise one line
/// "<field>: <what is allowed> (got <value>)", field being a DisturbanceRequest member
/// (axis, shape, amplitude, frequency_hz, phase, offset, start, duration, width).
/// start < 0 means now; duration <= 0 means until cleared (IDL contract).
std::string checkAdd(const ::uvms::DisturbanceRequest& req, const DisturbanceLimits& limits);

/// The schedule entry for a valid ADD request (start_now: the time "now" resolves to).
sim::DisturbanceSpec toSpec(const ::uvms::DisturbanceRequest& req, double start_now,
                            const std::string& id);

/// A number as the reasons print it (10 significant digits).
std::string formatNumber(double v);

/// IDL shape <-> sim shape; false for a value outside the enum.
bool shapeFromIdl(std::int64_t shape, sim::DisturbanceShape& out);
::uvms::DisturbanceShape shapeToIdl(sim::DisturbanceShape shape);

}  // namespace uvms::disturbance
