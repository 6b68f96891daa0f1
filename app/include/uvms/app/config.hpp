#pragma once
/// @file JSON scenario files -> sim::Scenario, every key validated (docs/scenario.md).
#include <stdexcept>
#include <string>
#include <string_view>

#include <uvms/sim/scenario.hpp>

namespace uvms::config {

using plant::Vec4;

/// A one-line error naming the source, the key path and what is allowed, e.g.
/// "config/paper.json: plant.link_mass: must be a number > 0 (got -3)".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads and validates a scenario file. Throws ConfigError.
sim::Scenario loadScenarioFile(const std::string& path);
/// Same for JSON text; `source` names it in error messages. Throws ConfigError.
sim::Scenario parseScenario(std::string_view json_text, const std::string& source);

}  // namespace uvms::config
