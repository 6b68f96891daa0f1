#pragma once
// A stand-in for an IDL sample (vehicle_id(), step()) so the join rules are tested without
// DDS types.
#include <cstdint>

namespace uvms::runtime_test {

struct Sample {
  std::uint32_t vehicle = 1;
  std::uint64_t k = 0;
  double value = 0.0;
  std::uint32_t vehicle_id() const { return vehicle; }
  std::uint64_t step() const { return k; }
};

inline Sample at(std::uint64_t k, double value = 0.0) { return Sample{1, k, value}; }

}  // namespace uvms::runtime_test
