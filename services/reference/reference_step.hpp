#pragma once
/// @file The reference generator's step: Reference(k) from the scenario's trajectory at
/// t_k = k dt, exactly as the in-process runner computes it (so the values match bitwise).
#include <cstdint>

#include <uvms/sim/scenario.hpp>

#include "uvms.h"

namespace uvms::reference {

class ReferenceStep {
 public:
  explicit ReferenceStep(const sim::Scenario& scenario) : scenario_(scenario) {}
  void step(std::uint32_t vehicle_id, std::uint64_t k, ::uvms::Reference& out);

 private:
  sim::Scenario scenario_;
  control::Reference r_;
};

}  // namespace uvms::reference
