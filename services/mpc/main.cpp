// uvms-mpc: the MPC core. MpcLaw::compute + rmpf::combine -> ActuatorCommand.
#include "mpc_service.hpp"

int main(int argc, char** argv) {
  uvms::mpc_service::MpcService service;
  return uvms::runtime::run(service, argc, argv);
}
