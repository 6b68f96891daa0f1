#pragma once
/// @file The scenario a service runs, from its --scenario file.
#include <string>

#include <uvms/sim/scenario.hpp>

namespace uvms::conversions {

/// Loads and validates the file; throws std::invalid_argument "--scenario: <what>" (one
/// line: the runtime makes it exit 2).
sim::Scenario loadScenario(const std::string& path);

}  // namespace uvms::conversions
