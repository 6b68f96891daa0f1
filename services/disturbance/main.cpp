// uvms-disturbance: the disturbance injector of the distributed loop (docs/architecture.md).
#include <uvms/dds/lifecycle.hpp>

#include "disturbance_service.hpp"

int main(int argc, char** argv) {
  uvms::dds::Waker waker;
  uvms::dds::SignalWatcher signals(waker);  // first: before any other thread exists
  uvms::services::Options options;
  uvms::services::DisturbanceServiceOptions dist_options;
  uvms::sim::Scenario scenario;
  const int parsed = uvms::services::parseCommandLine(
      argc, argv, "disturbance", options, scenario, [&](CLI::App& app) {
        app.add_option("--lookahead", dist_options.lookahead,
                       "Steps published ahead of the newest state")
            ->check(CLI::Range(1, 48))
            ->capture_default_str();
        app.add_option("--settle-ms", dist_options.settle_ms,
                       "Extra wait after the first reader matched [ms]")
            ->check(CLI::Range(0, 10000))
            ->capture_default_str();
        app.add_option("--max-amplitude", dist_options.max_amplitude,
                       "Largest |amplitude| and |offset| a request may set [N or N m]")
            ->check(CLI::PositiveNumber)
            ->capture_default_str();
      });
  if (parsed >= 0) return parsed;
  const int code = uvms::services::runWithParticipant(
      "disturbance", options, waker,
      [&](const uvms::services::Options& vehicle, uvms::dds::Participant& participant,
          uvms::dds::Waker& vehicle_waker) {
        uvms::services::DisturbanceService service(vehicle, dist_options, scenario, participant,
                                                   vehicle_waker);
        return service.run();
      });
  if (signals.signal_received() != 0)
    spdlog::info("stopped on signal {}", signals.signal_received());
  return code;
}
