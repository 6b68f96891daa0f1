// The supervisor's status stream, replayed through the consumers' StatusTracker, gives
// bitwise the w(k) of the in-process runner (same plan), for every consumer step.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <uvms/app/config.hpp>
#include <uvms/sim/mode_schedule.hpp>
#include <uvms/sim/runner.hpp>
#include <uvms/conversions/status.hpp>

#include "planner.hpp"

namespace {

using uvms::supervisor::Planner;
using uvms::supervisor::PlannedSwitch;

struct WeightSink final : uvms::sim::SampleSink {
  std::vector<double> w;
  void consume(const uvms::sim::Sample& s) override { w.push_back(s.weight); }
};

uvms::sim::Scenario shortScenario(double duration) {
  uvms::sim::Scenario s = uvms::config::loadScenarioFile(UVMS_PAPER_SCENARIO);
  s.duration = duration;
  s.blend_time = 0.05;  // 50 steps: several switches inside one run
  return s;
}

std::vector<double> inProcessWeights(const uvms::sim::Scenario& sc, const uvms::sim::ModePlan& plan) {
  WeightSink sink;
  uvms::sim::runInProcess(sc, plan, sink);
  return sink.w;
}

std::vector<PlannedSwitch> toPlanned(const uvms::sim::ModePlan& plan, double dt) {
  std::vector<PlannedSwitch> out;
  const auto steps = uvms::sim::planSwitchSteps(plan, dt);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    PlannedSwitch p;
    p.step = static_cast<std::uint64_t>(steps[i]);
    p.mode = plan.switches[i].mode == uvms::sim::Mode::kRmpf ? ::uvms::MODE_RMPF : ::uvms::MODE_MPC;
    out.push_back(p);
  }
  return out;
}

/// Lockstep protocol replay: a status at start and one per state j; the consumer at step k
/// has seen (only the last of every `every` statuses, as KEEP_LAST 1 may coalesce) and
/// must find the status valid through k.
std::vector<double> distributedWeights(const uvms::sim::Scenario& sc, const uvms::sim::ModePlan& plan,
                                       std::uint64_t lookahead, int every) {
  Planner planner(toPlanned(plan, sc.dt), uvms::sim::blendSteps(sc.blend_time, sc.dt), lookahead, true);
  uvms::conversions::StatusTracker tracker;
  ::uvms::SupervisorStatus st;
  planner.advance(0);
  planner.fill(0, 0, sc.dt, st);
  tracker.absorb(st);
  std::vector<double> w;
  const auto n = static_cast<std::uint64_t>(sc.steps());
  for (std::uint64_t k = 0; k < n; ++k) {
    planner.advance(k);  // the supervisor saw PlantState(k)
    planner.fill(0, k, sc.dt, st);
    if (static_cast<int>(k % static_cast<std::uint64_t>(every)) == every - 1 || !tracker.has(k))
      tracker.absorb(st);
    EXPECT_TRUE(tracker.has(k)) << "step " << k;
    EXPECT_EQ(planner.weight(k), tracker.weight(k)) << "step " << k;
    w.push_back(tracker.weight(k));
    tracker.prune(k);
  }
  EXPECT_EQ(tracker.missedRamps(), 0u);
  return w;
}

void expectBitwiseEqual(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i] && bad++ < 5) ADD_FAILURE() << "w(" << i << "): " << a[i] << " vs " << b[i];
  EXPECT_EQ(bad, 0u);
}

uvms::sim::ModePlan plan(std::vector<std::pair<double, uvms::sim::Mode>> sw) {
  uvms::sim::ModePlan p;
  for (auto& [t, m] : sw) p.switches.push_back({t, m});
  return p;
}

using M = uvms::sim::Mode;

TEST(SupervisorPlanner, WeightsEqualInProcessForPlans) {
  const auto sc = shortScenario(0.4);
  const std::vector<uvms::sim::ModePlan> plans{
      plan({{0.0, M::kRmpf}}),
      plan({{0.0, M::kMpc}}),
      plan({{0.0, M::kMpc}, {0.1, M::kRmpf}}),
      // inside one horizon, mid-blend reversals, equal times, a switch never reached
      plan({{0.0, M::kMpc}, {0.101, M::kRmpf}, {0.103, M::kMpc}, {0.104, M::kRmpf},
            {0.2, M::kMpc}, {0.2, M::kRmpf}, {0.23, M::kMpc}, {0.5, M::kRmpf}}),
      plan({{0.0, M::kRmpf}, {0.0, M::kMpc}, {0.0004, M::kRmpf}}),
  };
  for (std::size_t i = 0; i < plans.size(); ++i) {
    SCOPED_TRACE("plan " + std::to_string(i));
    const auto ref = inProcessWeights(sc, plans[i]);
    for (std::uint64_t W : {1u, 8u, 50u})
      for (int every : {1, 3}) {
        SCOPED_TRACE("W " + std::to_string(W) + " every " + std::to_string(every));
        expectBitwiseEqual(distributedWeights(sc, plans[i], W, every), ref);
      }
  }
}

TEST(SupervisorPlanner, RequestTakesEffectBeyondEveryPromisedStep) {
  const auto sc = shortScenario(0.2);
  Planner planner(toPlanned(plan({{0.0, M::kMpc}}), sc.dt), 50, 8, true);
  for (std::uint64_t j = 0; j <= 20; ++j) planner.advance(j);
  const std::uint64_t promised = planner.promised();
  EXPECT_EQ(promised, 28u);
  PlannedSwitch req;
  req.mode = ::uvms::MODE_RMPF;
  req.request = true;
  const std::uint64_t at = planner.schedule(req, -1.0, sc.dt);
  EXPECT_EQ(at, promised + 1);
  for (std::uint64_t k = 0; k <= promised; ++k) EXPECT_EQ(planner.weight(k), 0.0);
  planner.advance(21);
  ASSERT_EQ(planner.applied().size(), 2u);
  EXPECT_EQ(planner.applied().back().what.step, at);
  EXPECT_EQ(planner.weight(at), 0.0);  // the ramp starts at the weight in force
  EXPECT_GT(planner.weight(at + 1), 0.0);
  EXPECT_EQ(planner.weight(at + 50), 1.0);
  // A request for a time later than the horizon keeps its time.
  PlannedSwitch later = req;
  later.mode = ::uvms::MODE_HOLD;
  EXPECT_EQ(planner.schedule(later, 0.15, sc.dt), 150u);
}

TEST(SupervisorPlanner, ModePlanText) {
  const auto p = uvms::supervisor::parseModePlan("0:mpc,10:rmpf,12.5:hold", 0.001);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[1].step, 10000u);
  EXPECT_EQ(p[2].mode, ::uvms::MODE_HOLD);
  EXPECT_THROW(uvms::supervisor::parseModePlan("0:fast", 0.001), std::invalid_argument);
  EXPECT_THROW(uvms::supervisor::parseModePlan("5:mpc,1:rmpf", 0.001), std::invalid_argument);
  EXPECT_THROW(uvms::supervisor::parseModePlan("x:mpc", 0.001), std::invalid_argument);
}

}  // namespace
