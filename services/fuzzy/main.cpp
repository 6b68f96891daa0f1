// uvms-fuzzy: the compensator (Lyapunov perturbation estimator + 49-rule fuzzy).
#include "fuzzy_service.hpp"

int main(int argc, char** argv) {
  uvms::fuzzy::FuzzyService service;
  return uvms::runtime::run(service, argc, argv);
}
