#pragma once
/// @file uvmsctl: one file per subcommand (mode_command.cpp, status_command.cpp, ...). Each
/// registers itself on the app with add<Name>Command and runs after parsing; input is
/// validated before any DDS traffic.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/exit_codes.hpp>
#include <uvms/runtime/options.hpp>
#include <uvms/runtime/teardown_watchdog.hpp>

namespace uvms::ctl {

/// Exit codes: the one table of runtime/exit_codes.hpp (0 ok / accepted, 1 DDS could not
/// start, 2 bad input, 3 nobody answered in time, 4 rejected).
inline constexpr int kOk = runtime::kExitOk;
inline constexpr int kDdsError = runtime::kExitFailed;
inline constexpr int kUsage = runtime::kExitUsage;
inline constexpr int kNoAnswer = runtime::kExitNoAnswer;
inline constexpr int kRejected = runtime::kExitRejected;

/// Options every subcommand shares (runtime::CommandLine parses them).
using Global = runtime::ToolOptions;

/// A subcommand: its CLI11 sub-app and what runs when it was chosen. A command using DDS
/// returns runtime::BoundedExit: its entities are then deleted under a bound.
struct Command {
  CLI::App* app = nullptr;
  std::function<runtime::BoundedExit(const Global&)> run;
};

Command addModeCommand(CLI::App& app);
Command addStatusCommand(CLI::App& app);
Command addInjectCommand(CLI::App& app);  // disturbance_commands.cpp
Command addClearCommand(CLI::App& app);   // disturbance_commands.cpp
Command addListCommand(CLI::App& app);    // disturbance_commands.cpp
Command addTopicsCommand(CLI::App& app);  // monitor_commands.cpp
Command addEchoCommand(CLI::App& app);    // monitor_commands.cpp
Command addRecordCommand(CLI::App& app);  // monitor_commands.cpp
Command addPlotCommand(CLI::App& app);    // plot_command.cpp
Command addHelpCommand(CLI::App& app);    // help_command.cpp

/// `uvmsctl record`'s options (text, converted strictly by record()).
struct RecordArgs {
  std::string out, duration, timeout;
  std::string clock = "realtime";
  std::string scenario, vehicle_id;
};
/// The code behind `uvmsctl record`: joins the vehicle's streams into a.out until the
/// duration, the run's end or waker's stop; quiet: no progress and no summary line.
/// Returns kOk, kNoAnswer (no plant state; nothing written) or kUsage (bad options).
runtime::BoundedExit record(const Global& g, const RecordArgs& a, runtime::Waker& waker, bool quiet);

/// Participant for a tool (domain/QoS from the globals). Throws on DDS errors.
std::unique_ptr<runtime::Participant> makeParticipant(const Global& g, const std::string& name);

/// Adds --timeout S to a subcommand: the one wait of every command for an answer or a
/// first sample (default runtime::kToolTimeoutS).
void addTimeout(CLI::App* sub, std::string& text);
/// The --timeout value [s]: a decimal number in (0, 3600]; the default when empty. Throws
/// runtime::UsageError.
double timeoutOf(const std::string& text);

/// Adds --vehicle-id N (default 0) and converts it strictly (0..4294967295).
void addVehicle(CLI::App* sub, std::string& text);
std::uint32_t vehicleOf(const std::string& text);

/// Prints "no <who> answered within S s on domain D (source), QoS files" and returns kNoAnswer.
int noAnswer(const Global& g, const std::string& who, double timeout);

/// Waits for `service`'s RequestAck of req until `until`, resending req (same id) every
/// second while none came: the tool's ack reader may have matched another service's ack
/// writer first, so the first (VOLATILE) ack can be lost; the services answer a repeat with
/// their stored ack and do not apply it twice. Prints "accepted: ..." / "rejected: ..." and
/// returns kOk / kRejected; kNoAnswer (nothing printed) at the deadline.
template <class Request>
int awaitAck(runtime::Writer<Request>& writer, runtime::Reader<::uvms::RequestAck>& acks,
             runtime::Waker& waker, const Request& req, const char* service,
             std::chrono::steady_clock::time_point until) {
  using Clock = std::chrono::steady_clock;
  auto left = [&] {
    return std::max(std::chrono::milliseconds(0),
                    std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()));
  };
  auto resend = Clock::now() + std::chrono::seconds(1);
  ::uvms::RequestAck ack;
  while (left().count() > 0) {
    waker.waitFor(std::min(left(), std::chrono::milliseconds(100)),
                   [&] { return acks.queued() > 0; });
    if (Clock::now() >= resend && acks.queued() == 0) {
      writer.write(req);
      resend = Clock::now() + std::chrono::seconds(1);
    }
    while (acks.pop(ack)) {
      if (ack.request_id() != req.request_id() || std::string(ack.service().c_str()) != service)
        continue;
      std::printf("%s: %s\n", ack.accepted() ? "accepted" : "rejected", ack.reason().c_str());
      return ack.accepted() ? kOk : kRejected;
    }
  }
  return kNoAnswer;
}

}  // namespace uvms::ctl
