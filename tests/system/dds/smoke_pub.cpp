// Smoke-test publisher. --mode state: waits for one reader, writes --count PlantState
// samples whose values are a known function of the step (smoke_values.hpp), waits until
// they are acknowledged, exits 0. --mode status: writes one transient-local
// SupervisorStatus, prints "WRITTEN", then stays until SIGTERM (a late reader must still
// get the sample) and exits 0.
#include <cstdio>

#include <CLI/CLI.hpp>

#include <uvms/runtime/signals.hpp>
#include <uvms/runtime/endpoints.hpp>

#include "smoke_values.hpp"

using namespace uvms::runtime;

int main(int argc, char** argv) {
  Waker waker;
  SignalWatcher signals([&waker] { waker.requestStop(); });
  std::string mode = "state";
  std::uint32_t domain = 0, vehicle = 7;
  int count = 20;
  bool before_match = false;
  CLI::App app{"uvms DDS smoke publisher"};
  app.add_option("--mode", mode)->check(CLI::IsMember({"state", "status"}));
  app.add_option("--domain", domain);
  app.add_option("--vehicle", vehicle);
  app.add_option("--count", count);
  app.add_flag("--before-match", before_match,
               "state: write before any reader exists, print WRITTEN, then wait for one");
  CLI11_PARSE(app, argc, argv);

  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // "WRITTEN" must reach the test at once
  try {
    ParticipantOptions popts;
    popts.domain_id = domain;
    popts.name = "uvms_smoke_pub";
    Participant participant(popts);
    if (mode == "state") {
      Writer<uvms::PlantState> writer(participant, kPlantStateTopic);
      const auto writeAll = [&] {
        for (int k = 0; k < count; ++k) {
          uvms::PlantState s;
          smoke::fillState(vehicle, static_cast<std::uint64_t>(k), s);
          if (!writer.write(s)) return false;
        }
        return true;
      };
      if (before_match) {
        if (!writeAll()) return 1;
        std::printf("WRITTEN\n");
        std::fflush(stdout);
      }
      if (!writer.waitForMatched(1, std::chrono::seconds(10), &waker)) {
        std::fprintf(stderr, "pub: no reader matched\n");
        return 1;
      }
      if (!before_match && !writeAll()) return 1;
      const eprosima::fastrtps::Duration_t five_s(5, 0);
      if (writer.native()->wait_for_acknowledgments(five_s) !=
          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        std::fprintf(stderr, "pub: samples not acknowledged (matched %d)\n", writer.matched());
        return 1;
      }
      return 0;
    }
    Writer<uvms::SupervisorStatus> writer(participant, kSupervisorStatusTopic);
    uvms::SupervisorStatus s;
    smoke::fillStatus(vehicle, s);
    if (!writer.write(s)) return 1;
    std::printf("WRITTEN\n");
    std::fflush(stdout);
    // Bounded: the test kills us with SIGTERM long before this.
    waker.waitFor(std::chrono::seconds(30), [] { return false; });
    return waker.stopRequested() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pub: %s\n", e.what());
    return 3;
  }
}
