#pragma once
/// @file `uvms-launch paper`: the in-process comparison (as uvms-sim paper) plus three
/// distributed lockstep runs (mpc, rmpf, mpc -> rmpf switch), compared sample by sample.
#include <string>

#include "run.hpp"

namespace uvms::launch {

struct PaperConfig {
  std::string scenario = "config/paper.json";
  std::string out = "out/paper";
  bool no_robustness = false;
  double switch_time = 10.0;  ///< [s] plan of the switch run: 0:mpc, switch_time:rmpf
  RunConfig base;             ///< profile, timeout, domain, bin_dir, log level, grace
};

int runPaper(const PaperConfig& config);

}  // namespace uvms::launch
