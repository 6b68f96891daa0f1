// uvms-plant: the true plant of the distributed loop (docs/architecture.md).
#include "plant_service.hpp"

int main(int argc, char** argv) {
  uvms::plant_service::PlantService service;
  return uvms::runtime::run(service, argc, argv);
}
