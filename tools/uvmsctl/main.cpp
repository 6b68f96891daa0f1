// uvmsctl: operate a running uvms-rmpf system (mode, status, inject, clear, list, ...).
#include <cstdio>
#include <exception>
#include <vector>

#include <spdlog/spdlog.h>

#include <uvms/dds/lifecycle.hpp>
#include <uvms/svc/kit.hpp>

#include "uvmsctl.hpp"

namespace uvms::ctl {

std::unique_ptr<dds::Participant> makeParticipant(const Global& g, const std::string& name) {
  dds::ParticipantOptions o;
  o.domain_id = svc::resolveDomain(g.domain);
  o.name = "uvmsctl_" + name;
  o.qos_file = g.qos_file;
  return std::make_unique<dds::Participant>(o);
}

void checkTimeout(double seconds) {
  if (!(seconds > 0.0 && seconds <= 3600.0))
    throw std::invalid_argument("--timeout: must be in (0, 3600] seconds (got " +
                                std::to_string(seconds) + ")");
}

}  // namespace uvms::ctl

int main(int argc, char** argv) {
  using namespace uvms::ctl;
  CLI::App app{"uvmsctl: operate a running uvms-rmpf system"};
  Global g;
  app.add_option("--qos", g.qos_file, "Fast DDS XML profiles (default: $FASTRTPS_DEFAULT_PROFILES_FILE)");
  app.add_option("--domain", g.domain, "DDS domain id (default: $UVMS_DDS_DOMAIN or 0)");
  app.add_option("--log-level", g.log_level, "trace|debug|info|warn|error (default warn)");
  app.require_subcommand(1);
  std::vector<Command> commands{addModeCommand(app),   addStatusCommand(app),
                                addInjectCommand(app), addClearCommand(app),
                                addListCommand(app),   addTopicsCommand(app),
                                addEchoCommand(app),   addRecordCommand(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "uvmsctl: %s (see --help)\n", e.what());
    return kUsage;
  }
  try {
    uvms::dds::setup_logging("uvmsctl", g.log_level);
    uvms::svc::resolveDomain(g.domain);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvmsctl: %s\n", e.what());
    return kUsage;
  }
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
