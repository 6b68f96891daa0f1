// uvms-disturbance: the disturbance injector of the distributed loop (docs/architecture.md).
#include "disturbance_service.hpp"

int main(int argc, char** argv) {
  uvms::disturbance::DisturbanceService service;
  return uvms::runtime::run(service, argc, argv);
}
