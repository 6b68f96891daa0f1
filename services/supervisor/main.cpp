// uvms-supervisor: mode plan + runtime ModeRequests -> SupervisorStatus (transient-local).
#include "supervisor_service.hpp"

int main(int argc, char** argv) {
  uvms::supervisor::SupervisorService service;
  return uvms::runtime::run(service, argc, argv);
}
