// uvmsctl: operate a running uvms-rmpf system (mode, status, inject, clear, list, ...).
#include <cstdio>
#include <exception>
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
  return std::make_unique<runtime::Participant>(o);
}

void checkTimeout(double seconds) {
  if (!(seconds > 0.0 && seconds <= 3600.0))
    throw std::invalid_argument("--timeout: must be in (0, 3600] seconds (got " +
                                std::to_string(seconds) + ")");
}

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
                                addEchoCommand(app),   addRecordCommand(app)};
  if (const int code = command_line.parse(argc, argv); code >= 0) return code;
  for (const auto& c : commands)
    if (c.app->parsed()) {
      try {
        return c.run(g);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "uvmsctl: %s\n", e.what());
        return kDdsError;
      }
    }
  return kUsage;
}
