#pragma once
/// @file `uvms-launch compare`: a recording made elsewhere (containers, network namespaces,
/// other machines) against the in-process run of the same scenario and mode plan.
#include <string>

namespace uvms::launch {

struct CompareConfig {
  std::string scenario;        ///< the scenario the recording ran
  std::string csv;             ///< the recording (uvms-recorder / uvms-launch run.csv)
  std::string mode_plan;       ///< "0:mpc,1.5:rmpf" ("" = the scenario's plan)
  double tolerance = 1e-9;     ///< largest |recorded - in-process| accepted
  std::string out;             ///< comparison JSON written atomically ("" = stdout only)
  std::string inprocess_csv;   ///< keep the in-process run there ("" = not written)
};

/// 0 when rows, steps and modes match and every signal is within the tolerance, 1 when
/// not, 2 on a bad scenario, plan or recording (one line on stderr).
int runCompare(const CompareConfig& config);

}  // namespace uvms::launch
