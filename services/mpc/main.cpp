// uvms-mpc: the MPC core. MpcLaw::compute + rmpf::combine -> ActuatorCommand.
#include "mpc_service.hpp"

int main(int argc, char** argv) {
  uvms::svc::Options options;
  uvms::mpcsvc::MpcOptions mpc;
  return uvms::svc::runService(
      argc, argv, "mpc", "uvms-rmpf MPC core: closed-form MPC + blend of the compensation",
      [&](CLI::App& app) {
        app.add_option("--comp-wait-us", mpc.comp_wait_us,
                       "realtime: wait for the step's compensation [us], default 200");
        app.add_option("--comp-max-age-ms", mpc.comp_max_age_ms,
                       "realtime: use an older compensation only while at most this old [ms], "
                       "then plain MPC until it returns; default 20");
      },
      [&] { return std::make_unique<uvms::mpcsvc::MpcService>(mpc); }, options);
}
