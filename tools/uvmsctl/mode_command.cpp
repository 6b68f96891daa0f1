// uvmsctl mode mpc|rmpf|hold [--at T] [--timeout S] [--vehicle-id N]: one ModeRequest
// (resent with the same id each second until answered), then the supervisor's RequestAck.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <unistd.h>

#include <uvms/conversions/conversions.hpp>
#include <uvms/runtime/topics.hpp>

#include "uvmsctl.hpp"

namespace uvms::ctl {

namespace {

struct ModeArgs {
  std::string mode;
  double at = -1.0;
  double timeout = 5.0;
  std::uint32_t vehicle_id = 0;
};

int runMode(const Global& g, const ModeArgs& a) {
  // Everything checked before any DDS traffic.
  ::uvms::Mode mode;
  if (!conversions::modeFromString(a.mode, mode)) {
    std::fprintf(stderr, "uvmsctl mode: '%s' is not a mode (allowed: mpc, rmpf, hold)\n",
                 a.mode.c_str());
    return kUsage;
  }
  if (!std::isfinite(a.at)) {
    std::fprintf(stderr, "uvmsctl mode: --at must be a finite time [s] (< 0 = now)\n");
    return kUsage;
  }
  try {
    checkTimeout(a.timeout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvmsctl mode: %s\n", e.what());
    return kUsage;
  }

  using namespace std::chrono;
  const auto deadline = steady_clock::now() + duration_cast<steady_clock::duration>(duration<double>(a.timeout));
  auto left = [&] {
    return std::max(milliseconds(0), duration_cast<milliseconds>(deadline - steady_clock::now()));
  };
  auto participant = makeParticipant(g, "mode");
  runtime::Waker waker;
  runtime::Reader<::uvms::RequestAck> acks(*participant, runtime::kRequestAckTopic, {16, &waker});
  runtime::Writer<::uvms::ModeRequest> writer(*participant, runtime::kModeRequestTopic);
  // Requests and acks are volatile: both directions must be matched before writing.
  if (!writer.waitForMatched(1, left()) || !acks.waitForMatched(1, left())) {
    std::printf("no supervisor answered within %g s\n", a.timeout);
    return kNoAnswer;
  }
  ::uvms::ModeRequest req;
  const auto id = (static_cast<std::uint64_t>(::getpid()) << 32) ^
                  static_cast<std::uint64_t>(steady_clock::now().time_since_epoch().count());
  req.vehicle_id(a.vehicle_id);
  req.request_id(id);
  req.requester("uvmsctl");
  req.mode(mode);
  req.at_time(a.at);
  if (!writer.write(req)) {
    std::fprintf(stderr, "uvmsctl mode: the request could not be written\n");
    return kDdsError;
  }
  const int rc = awaitAck(writer, acks, waker, req, "supervisor", deadline);
  if (rc != kNoAnswer) return rc;
  std::printf("no supervisor answered within %g s\n", a.timeout);
  return kNoAnswer;
}

}  // namespace

Command addModeCommand(CLI::App& app) {
  auto args = std::make_shared<ModeArgs>();
  CLI::App* sub = app.add_subcommand("mode", "switch the control mode (mpc, rmpf, hold)");
  sub->add_option("mode", args->mode, "mpc|rmpf|hold")->required();
  sub->add_option("--at", args->at, "simulation time to switch at [s]; < 0 = now (default)");
  sub->add_option("--timeout", args->timeout, "seconds to wait for the supervisor (default 5)");
  sub->add_option("--vehicle-id", args->vehicle_id, "vehicle addressed (default 0)");
  return Command{sub, [args](const Global& g) { return runMode(g, *args); }};
}

}  // namespace uvms::ctl
