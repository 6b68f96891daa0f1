// uvmsctl mode mpc|rmpf|hold [--at T] [--timeout S] [--vehicle-id N]: one ModeRequest
// (resent with the same id each second until answered), then the supervisor's RequestAck
// (which says when the switch takes effect, and when --at was already past).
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
  std::string mode, at, timeout, vehicle_id;
};

runtime::BoundedExit runMode(const Global& g, const ModeArgs& a) {
  // Everything checked before any DDS traffic.
  ::uvms::Mode mode;
  if (!conversions::modeFromString(a.mode, mode))
    throw runtime::UsageError("MODE: '" + a.mode + "' is not a mode (allowed: mpc, rmpf, hold)");
  const double at = a.at.empty() || a.at == "now" ? -1.0 : runtime::parseNumber("--at", a.at, 0.0, 1e9);
  const double timeout = timeoutOf(a.timeout);
  const std::uint32_t vehicle = vehicleOf(a.vehicle_id);

  using namespace std::chrono;
  const auto deadline = steady_clock::now() + duration_cast<steady_clock::duration>(duration<double>(timeout));
  auto left = [&] {
    return std::max(milliseconds(0), duration_cast<milliseconds>(deadline - steady_clock::now()));
  };
  auto participant = makeParticipant(g, "mode");
  runtime::Waker waker;
  runtime::Reader<::uvms::RequestAck> acks(*participant, runtime::kRequestAckTopic, {16, &waker});
  runtime::Writer<::uvms::ModeRequest> writer(*participant, runtime::kModeRequestTopic);
  // Requests and acks are volatile: both directions must be matched before writing.
  if (!writer.waitForMatched(1, left()) || !acks.waitForMatched(1, left()))
    return noAnswer(g, "supervisor", timeout);
  ::uvms::ModeRequest req;
  const auto id = (static_cast<std::uint64_t>(::getpid()) << 32) ^
                  static_cast<std::uint64_t>(steady_clock::now().time_since_epoch().count());
  req.vehicle_id(vehicle);
  req.request_id(id);
  req.requester("uvmsctl");
  req.mode(mode);
  req.at_time(at);
  if (!writer.write(req)) {
    std::fprintf(stderr, "uvmsctl mode: the request could not be written\n");
    return kDdsError;
  }
  const int rc = awaitAck(writer, acks, waker, req, "supervisor", deadline);
  if (rc != kNoAnswer) return rc;
  return noAnswer(g, "supervisor", timeout);
}

}  // namespace

Command addModeCommand(CLI::App& app) {
  auto args = std::make_shared<ModeArgs>();
  CLI::App* sub = app.add_subcommand("mode", "switch the control mode (mpc, rmpf, hold)");
  sub->add_option("mode", args->mode, "mpc|rmpf|hold")->required();
  sub->add_option("--at", args->at, "simulation time to switch at [s], or 'now' (default)");
  addTimeout(sub, args->timeout);
  addVehicle(sub, args->vehicle_id);
  return Command{sub, [args](const Global& g) { return runMode(g, *args); }};
}

}  // namespace uvms::ctl
