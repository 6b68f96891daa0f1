// uvmsctl: operate a running uvms-rmpf system (mode, status, inject, clear, list, ...).
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include <uvms/runtime/signals.hpp>

#include "uvmsctl.hpp"

namespace uvms::ctl {

std::unique_ptr<runtime::Participant> makeParticipant(const Global& g, const std::string& name) {
  runtime::ParticipantOptions o;
  o.domain_id = g.domain;
  o.name = "uvmsctl_" + name;
  o.qos = g.qos;
  o.shared_memory = false;  // a tool comes and goes: UDP leaves no mapping in the services
  return std::make_unique<runtime::Participant>(o);
}

void addTimeout(CLI::App* sub, std::string& text) {
  char help[96];
  std::snprintf(help, sizeof help, "seconds to wait for an answer or a first sample (default %g)",
                runtime::kToolTimeoutS);
  sub->add_option("--timeout", text, help)->type_name("S");
}

double timeoutOf(const std::string& text) {
  if (text.empty()) return runtime::kToolTimeoutS;
  return runtime::parseNumber("--timeout", text, 0.0, 3600.0, true);
}

void addVehicle(CLI::App* sub, std::string& text) {
  sub->add_option("--vehicle-id", text, "vehicle addressed (default 0)")->type_name("N");
}

std::uint32_t vehicleOf(const std::string& text) {
  if (text.empty()) return 0;
  return static_cast<std::uint32_t>(runtime::parseUnsigned("--vehicle-id", text, 0, 0xffffffffULL));
}

int noAnswer(const Global& g, const std::string& who, double timeout) {
  std::printf("no %s answered within %g s on %s\n", who.c_str(), timeout, g.where().c_str());
  return kNoAnswer;
}

namespace {

/// The first word that is not an option of uvmsctl itself names the command; CLI11 would
/// only say "A subcommand is required" for a word it does not know.
int checkCommandWord(int argc, char** argv, const CLI::App& app) {
  std::string names;
  for (const auto* sub : app.get_subcommands({}))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") return -1;
    if (a == "--qos" || a == "--domain" || a == "--log-level") {
      ++i;  // its value
      continue;
    }
    if (!a.empty() && a[0] == '-') continue;  // CLI11 reports unknown options itself
    for (const auto* sub : app.get_subcommands({}))
      if (sub->get_name() == a) return -1;
    std::fprintf(stderr, "uvmsctl: '%s' is not a command (allowed: %s; see uvmsctl help)\n",
                 a.c_str(), names.c_str());
    return kUsage;
  }
  std::fprintf(stderr, "uvmsctl: a command is required (allowed: %s; see uvmsctl help)\n",
               names.c_str());
  return kUsage;
}

}  // namespace

}  // namespace uvms::ctl

int main(int argc, char** argv) {
  using namespace uvms::ctl;
  uvms::runtime::CommandLine command_line("uvmsctl", "uvmsctl: operate a running uvms-rmpf system");
  Global g;
  command_line.addToolOptions(g);
  CLI::App& app = command_line.app();
  app.require_subcommand(1);
  std::vector<Command> commands{addModeCommand(app),   addStatusCommand(app), addInjectCommand(app),
                                addClearCommand(app),  addListCommand(app),   addTopicsCommand(app),
                                addEchoCommand(app),   addRecordCommand(app), addPlotCommand(app),
                                addHelpCommand(app)};
  if (const int code = checkCommandWord(argc, argv, app); code >= 0) return code;
  if (const int code = command_line.parse(argc, argv); code >= 0) return code;
  for (const auto& c : commands)
    if (c.app->parsed()) {
      try {
        return c.run(g).code();
      } catch (const uvms::runtime::UsageError& e) {
        std::fprintf(stderr, "uvmsctl %s: %s\n", c.app->get_name().c_str(), e.what());
        return kUsage;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "uvmsctl: %s\n", e.what());
        return kDdsError;
      }
    }
  return kUsage;
}
