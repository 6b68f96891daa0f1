#include <uvms/conversions/scenario.hpp>

#include <stdexcept>

#include <uvms/app/config.hpp>

namespace uvms::conversions {

sim::Scenario loadScenario(const std::string& path) {
  try {
    return config::loadScenarioFile(path);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    // loadScenarioFile names the file in its message; say it when it does not.
    throw std::invalid_argument("--scenario: " + (what.find(path) == std::string::npos ? path + ": " + what : what));
  }
}

}  // namespace uvms::conversions
