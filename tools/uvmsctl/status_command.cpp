// uvmsctl status [--json] [--timeout S] [--vehicle-id N]: the latest SupervisorStatus
// (transient-local, so a tool started late still sees it).
#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

#include <uvms/dds/conversions.hpp>
#include <uvms/dds/topics.hpp>

#include "uvmsctl.hpp"

namespace uvms::ctl {

namespace {

struct StatusArgs {
  bool json = false;
  double timeout = 3.0;
  std::uint32_t vehicle_id = 0;
};

nlohmann::json toJson(const ::uvms::SupervisorStatus& s) {
  return nlohmann::json{{"vehicle_id", s.vehicle_id()},
                        {"mode", dds::to_string(s.mode())},
                        {"previous_mode", dds::to_string(s.previous_mode())},
                        {"step", s.step()},
                        {"t", s.t()},
                        {"weight", s.weight()},
                        {"switch_count", s.switch_count()},
                        {"switch_step", s.switch_step()},
                        {"blend_steps", s.blend_steps()},
                        {"blend_from", s.blend_from()},
                        {"blend_to", s.blend_to()},
                        {"valid_through_step", s.valid_through_step()},
                        {"reason", std::string(s.reason().c_str())}};
}

int runStatus(const Global& g, const StatusArgs& a) {
  try {
    checkTimeout(a.timeout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvmsctl status: %s\n", e.what());
    return kUsage;
  }
  using namespace std::chrono;
  const auto deadline = steady_clock::now() + duration_cast<steady_clock::duration>(duration<double>(a.timeout));
  auto participant = makeParticipant(g, "status");
  dds::Waker waker;
  dds::Reader<::uvms::SupervisorStatus> reader(*participant, dds::kSupervisorStatusTopic,
                                               {0, &waker, 8});
  ::uvms::SupervisorStatus s;
  while (!reader.latest(a.vehicle_id, s)) {
    const auto now = steady_clock::now();
    if (now >= deadline) {
      std::printf("no supervisor status within %g s\n", a.timeout);
      return kNoAnswer;
    }
    waker.wait_for(std::min(duration_cast<nanoseconds>(deadline - now), nanoseconds(100ms)),
                   [&] { return reader.latest(a.vehicle_id, s); });
  }
  if (a.json) {
    std::printf("%s\n", toJson(s).dump().c_str());
  } else {
    std::printf("mode %s (from %s at step %llu, blend %u steps), step %llu, t %.6g s, weight %.6g, "
                "switches %u, valid through step %llu, reason: %s\n",
                dds::to_string(s.mode()), dds::to_string(s.previous_mode()),
                static_cast<unsigned long long>(s.switch_step()), s.blend_steps(),
                static_cast<unsigned long long>(s.step()), s.t(), s.weight(), s.switch_count(),
                static_cast<unsigned long long>(s.valid_through_step()), s.reason().c_str());
  }
  return kOk;
}

}  // namespace

Command addStatusCommand(CLI::App& app) {
  auto args = std::make_shared<StatusArgs>();
  CLI::App* sub = app.add_subcommand("status", "print the supervisor's latest status");
  sub->add_flag("--json", args->json, "one JSON object");
  sub->add_option("--timeout", args->timeout, "seconds to wait for a status (default 3)");
  sub->add_option("--vehicle-id", args->vehicle_id, "vehicle (default 0)");
  return Command{sub, [args](const Global& g) { return runStatus(g, *args); }};
}

}  // namespace uvms::ctl
