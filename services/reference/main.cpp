// uvms-reference: the desired trajectory of the distributed loop (docs/architecture.md).
#include <uvms/dds/lifecycle.hpp>

#include "reference_service.hpp"

int main(int argc, char** argv) {
  uvms::dds::Waker waker;
  uvms::dds::SignalWatcher signals(waker);  // first: before any other thread exists
  uvms::services::Options options;
  uvms::sim::Scenario scenario;
  std::uint64_t lookahead = 8;
  int settle_ms = 250;
  const int parsed = uvms::services::parseCommandLine(
      argc, argv, "reference", options, scenario, [&](CLI::App& app) {
        app.add_option("--lookahead", lookahead, "Steps published ahead of the newest state")
            ->check(CLI::Range(1, 48))
            ->capture_default_str();
        app.add_option("--settle-ms", settle_ms, "Extra wait after the first reader matched [ms]")
            ->check(CLI::Range(0, 10000))
            ->capture_default_str();
      });
  if (parsed >= 0) return parsed;
  const int code = uvms::services::runWithParticipant(
      "reference", options, waker,
      [&](const uvms::services::Options& vehicle, uvms::dds::Participant& participant,
          uvms::dds::Waker& vehicle_waker) {
        uvms::services::ReferenceService service(vehicle, lookahead, settle_ms, scenario,
                                                 participant, vehicle_waker);
        return service.run();
      });
  if (signals.signal_received() != 0)
    spdlog::info("stopped on signal {}", signals.signal_received());
  return code;
}
