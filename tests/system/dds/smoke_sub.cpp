// Smoke-test subscriber. --mode state: expects --count PlantState samples in order with
// the values smoke_values.hpp defines. --mode status: expects the SupervisorStatus that
// was written before this reader existed (transient-local). Prints "transports=<..>" and
// "OK"; exit 0 only when every value matched within --timeout seconds.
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
  double timeout_s = 10.0;
  CLI::App app{"uvms DDS smoke subscriber"};
  app.add_option("--mode", mode)->check(CLI::IsMember({"state", "status"}));
  app.add_option("--domain", domain);
  app.add_option("--vehicle", vehicle);
  app.add_option("--count", count);
  app.add_option("--timeout", timeout_s);
  CLI11_PARSE(app, argc, argv);
  const auto timeout = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(timeout_s));

  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // lines reach the test even if we are killed
  try {
    ParticipantOptions popts;
    popts.domain_id = domain;
    popts.name = "uvms_smoke_sub";
    Participant participant(popts);
    std::printf("transports=%s\n", participant.transportSummary().c_str());
    if (mode == "state") {
      Reader<uvms::PlantState> reader(participant, kPlantStateTopic,
                                      {static_cast<std::size_t>(count), &waker, 1});
      const auto deadline = std::chrono::steady_clock::now() + timeout;
      for (int k = 0; k < count; ++k) {
        uvms::PlantState got;
        const auto left = deadline - std::chrono::steady_clock::now();
        if (!waker.waitFor(left, [&] { return reader.queued() > 0; }) || !reader.pop(got)) {
          const auto c = reader.counters();
          std::fprintf(stderr, "sub: only %d of %d samples (matched %d, received %llu, lost %llu)\n",
                       k, count, reader.matched(), static_cast<unsigned long long>(c.received),
                       static_cast<unsigned long long>(c.samples_lost));
          return 1;
        }
        uvms::PlantState want;
        smoke::fillState(vehicle, static_cast<std::uint64_t>(k), want);
        if (!(got == want)) {
          std::fprintf(stderr, "sub: sample %d differs (step %llu)\n", k,
                       static_cast<unsigned long long>(got.step()));
          return 1;
        }
      }
    } else {
      Reader<uvms::SupervisorStatus> reader(participant, kSupervisorStatusTopic, {0, &waker, 1});
      uvms::SupervisorStatus got;
      if (!waker.waitFor(timeout, [&] { return reader.latest(vehicle, got); })) {
        std::fprintf(stderr, "sub: no status received (transient-local)\n");
        return 1;
      }
      uvms::SupervisorStatus want;
      smoke::fillStatus(vehicle, want);
      if (!(got == want)) {
        std::fprintf(stderr, "sub: status differs (reason '%s')\n", got.reason().c_str());
        return 1;
      }
    }
    std::printf("OK\n");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sub: %s\n", e.what());
    return 3;
  }
}
