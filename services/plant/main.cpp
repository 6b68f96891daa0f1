// uvms-plant: the true plant of the distributed loop (see docs/architecture.md).
#include <cstdio>

#include <uvms/dds/lifecycle.hpp>

#include "plant_service.hpp"

int main(int argc, char** argv) {
  uvms::dds::Waker waker;
  uvms::dds::SignalWatcher signals(waker);  // first: before any other thread exists
  uvms::services::Options options;
  uvms::services::PlantServiceOptions plant_options;
  uvms::sim::Scenario scenario;
  const int parsed = uvms::services::parseCommandLine(
      argc, argv, "plant", options, scenario, [&](CLI::App& app) {
        app.add_option("--min-state-readers", plant_options.min_state_readers,
                       "PlantState readers to wait for before publishing state 0 (6 per "
                       "vehicle in the domain)")
            ->check(CLI::Range(0, 4096))
            ->capture_default_str();
        app.add_option("--settle-ms", plant_options.settle_ms,
                       "Extra wait after the peers matched [ms]")
            ->check(CLI::Range(0, 10000))
            ->capture_default_str();
        app.add_option("--pace", plant_options.pace,
                       "Lockstep: at most R simulated seconds per wall second (0 = unpaced)")
            ->check(CLI::Range(0.0, 1e6));
      });
  if (parsed >= 0) return parsed;
  if (plant_options.pace > 0.0 && options.clock_mode == uvms::services::ClockMode::kRealtime) {
    std::fprintf(stderr, "uvms-plant: --pace applies to --clock lockstep only (realtime runs "
                         "at --rate-hz)\n");
    return uvms::services::kExitUsage;
  }
  const int code = uvms::services::runWithParticipant(
      "plant", options, waker,
      [&](const uvms::services::Options& vehicle, uvms::dds::Participant& participant,
          uvms::dds::Waker& vehicle_waker) {
        uvms::services::PlantService service(vehicle, plant_options, scenario, participant,
                                             vehicle_waker);
        return service.run();
      });
  if (signals.signal_received() != 0)
    spdlog::info("stopped on signal {}", signals.signal_received());
  return code;
}
