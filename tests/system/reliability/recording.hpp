#pragma once
// The recorder's CSV of a whole-loop run, for the real-time reliability tests.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <uvms/app/io.hpp>

namespace uvms::reliability_test {

/// The rows of a recording; a failure (and no rows) when it cannot be read.
inline std::vector<sim::Sample> readRecording(const std::string& path) {
  try {
    return io::readCsv(path);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "cannot read the recording " << path << ": " << e.what();
    return {};
  }
}

/// Per axis, the largest |q - q_ref| of the rows at or after t_from [s].
inline std::array<double, 4> largestError(const std::vector<sim::Sample>& rows, double t_from) {
  std::array<double, 4> e{0, 0, 0, 0};
  for (const sim::Sample& r : rows)
    if (r.t >= t_from)
      for (int i = 0; i < 4; ++i) e[i] = std::max(e[i], std::abs(r.q[i] - r.q_d[i]));
  return e;
}

}  // namespace uvms::reliability_test
