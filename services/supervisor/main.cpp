// uvms-supervisor: mode plan + runtime ModeRequests -> SupervisorStatus (transient-local).
#include "supervisor_service.hpp"

int main(int argc, char** argv) {
  uvms::svc::Options options;
  uvms::supervisor::SupervisorOptions sup;
  return uvms::svc::runService(
      argc, argv, "supervisor", "uvms-rmpf supervisor: mode plan and mode requests",
      [&](CLI::App& app) {
        app.add_option("--mode-plan", sup.mode_plan,
                       "switches TIME:MODE,... e.g. 0:mpc,10:rmpf (default: the scenario's)");
        app.add_option("--lookahead", sup.lookahead, "lockstep horizon W [steps], default 8");
        app.add_option("--status-hz", sup.status_hz, "realtime status rate [Hz], default 10");
      },
      [&] { return std::make_unique<uvms::supervisor::SupervisorService>(sup); }, options);
}
