// uvms-fuzzy: the compensator (Lyapunov perturbation estimator + 49-rule fuzzy).
#include "fuzzy_service.hpp"

int main(int argc, char** argv) {
  uvms::svc::Options options;
  return uvms::svc::runService(
      argc, argv, "fuzzy", "uvms-rmpf compensator: perturbation estimator + fuzzy", nullptr,
      [] { return std::make_unique<uvms::fuzzysvc::FuzzyService>(); }, options);
}
