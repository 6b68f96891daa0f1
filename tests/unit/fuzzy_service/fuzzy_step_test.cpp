// The compensator's step learns from mpc's command for the step before which weight mpc
// really applied to its last compensation: plain MPC (the compensation late, expired or
// refused) reaches the estimator as withheld, so it does not integrate a loop it is not in.
#include <cmath>

#include <gtest/gtest.h>

#include <uvms/conversions/scenario.hpp>

#include "fuzzy_step.hpp"

namespace uvms::fuzzy {
namespace {

::uvms::PlantState stateAt(std::uint64_t k, double dt) {
  ::uvms::PlantState s;
  s.vehicle_id(0);
  s.step(k);
  s.t(static_cast<double>(k) * dt);
  // An error that grows with k: the estimator has something to integrate.
  const double e = 0.01 * static_cast<double>(k);
  s.q({e, -e, 0.5 * e, 0.5 * e});
  s.qd({0.1, -0.1, 0.05, 0.05});
  return s;
}

::uvms::ActuatorCommand commandAt(std::uint64_t k, double weight) {
  ::uvms::ActuatorCommand c;
  c.vehicle_id(0);
  c.step(k);
  c.weight(weight);
  c.mode(::uvms::MODE_RMPF);
  return c;
}

// Three compensators see the same states: one never sees a command (the old behaviour),
// one the commands of a loop that applied the ramp's weight 1, one a plain-MPC fallback
// (weight 0) for steps 2..9.
TEST(CompensatorStep, APlainMpcCommandReachesTheEstimatorAndTheRampsWeightChangesNothing) {
  const sim::Scenario scenario = conversions::loadScenario(UVMS_PAPER_JSON);
  CompensatorStep untold(scenario), applied(scenario), fallback(scenario);
  ::uvms::Reference r;
  r.vehicle_id(0);
  ::uvms::Compensation a, b, c;
  double diverged = 0.0;
  for (std::uint64_t k = 0; k < 20; ++k) {
    r.step(k);
    const ::uvms::PlantState s = stateAt(k, scenario.dt);
    const ::uvms::ActuatorCommand one = commandAt(k - 1, 1.0);
    const ::uvms::ActuatorCommand zero = commandAt(k - 1, k >= 3 && k < 11 ? 0.0 : 1.0);
    untold.step(s, r, 1.0, ::uvms::MODE_RMPF, 0, nullptr, a);
    applied.step(s, r, 1.0, ::uvms::MODE_RMPF, 0, k > 0 ? &one : nullptr, b);
    fallback.step(s, r, 1.0, ::uvms::MODE_RMPF, 0, k > 0 ? &zero : nullptr, c);
    for (int i = 0; i < 4; ++i) {
      // The ramp's weight applied: bitwise the compensator that was told nothing.
      EXPECT_EQ(a.delta_est()[i], b.delta_est()[i]) << "step " << k;
      EXPECT_EQ(a.total()[i], b.total()[i]) << "step " << k;
      diverged = std::max(diverged, std::abs(c.delta_est()[i] - a.delta_est()[i]));
    }
    if (k <= 3) {
      EXPECT_EQ(c.delta_est()[0], a.delta_est()[0]) << "step " << k << ": nothing withheld yet";
    }
  }
  EXPECT_GT(diverged, 0.0) << "the fallback never reached the estimator";
  EXPECT_EQ(fallback.reweighted(), 8u);  // the commands of steps 2..9
  EXPECT_EQ(applied.reweighted(), 0u);
  // A command for another step than the last output (a skipped step, a forged stale one) is
  // no account of that output: ignored.
  CompensatorStep skipped(scenario), plain(scenario);
  ::uvms::Compensation d, e;
  for (std::uint64_t k = 0; k < 6; ++k) {
    r.step(k);
    const ::uvms::ActuatorCommand old = commandAt(k >= 2 ? k - 2 : 0, 0.0);
    skipped.step(stateAt(k, scenario.dt), r, 1.0, ::uvms::MODE_RMPF, 0, k >= 2 ? &old : nullptr, d);
    plain.step(stateAt(k, scenario.dt), r, 1.0, ::uvms::MODE_RMPF, 0, nullptr, e);
    EXPECT_EQ(d.delta_est()[0], e.delta_est()[0]) << "step " << k;
  }
  EXPECT_EQ(skipped.reweighted(), 0u);
  // The plant applied another command than that step's (a late one left an older in force):
  // the torque it reports is not that command's, so its weight tells nothing.
  CompensatorStep late(scenario);
  for (std::uint64_t k = 0; k < 6; ++k) {
    r.step(k);
    ::uvms::ActuatorCommand other = commandAt(k > 0 ? k - 1 : 0, 0.0);
    other.tau({1.0, 0.0, 0.0, 0.0});  // the states report tau_applied 0
    late.step(stateAt(k, scenario.dt), r, 1.0, ::uvms::MODE_RMPF, 0, k > 0 ? &other : nullptr, d);
  }
  EXPECT_EQ(late.reweighted(), 0u);
}

}  // namespace
}  // namespace uvms::fuzzy
