// uvms-reference: the desired trajectory of the distributed loop (docs/architecture.md).
#include "reference_service.hpp"

int main(int argc, char** argv) {
  uvms::reference::ReferenceService service;
  return uvms::runtime::run(service, argc, argv);
}
