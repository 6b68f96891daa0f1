// The join of a step consumer without DDS: lockstep (every needed input of step k exactly,
// in order) and real time (the trigger starts step k; waits, older samples, absence).
#include <vector>

#include <gtest/gtest.h>

#include <uvms/runtime/join.hpp>
#include <uvms/runtime/run_end.hpp>

#include "sample.hpp"

namespace uvms::runtime_test {
namespace {

using runtime::ClockMode;
using runtime::Join;
using runtime::StepInput;

constexpr std::int64_t kMs = 1000000;

struct Consumer {
  // Real time: one step per millisecond of the reader's clock (it moves the windows).
  explicit Consumer(ClockMode clock) : join(clock, 1000, clock == ClockMode::kRealtime ? kMs : 0) {}
  StepInput<Sample> state{"PlantState"};
  StepInput<Sample> ref{"Reference"};
  StepInput<Sample> comp{"Compensation"};
  Join join;
  std::vector<std::uint64_t> ran;
  std::vector<const Sample*> comp_used;
  std::int64_t advance(std::int64_t now) {
    return join.advance(now, false, [&](std::uint64_t k) {
      ran.push_back(k);
      comp_used.push_back(comp.used());
    });
  }
};

TEST(RuntimeJoinLockstep, RunsEachStepOnceEveryNeededInputHoldsItInOrder) {
  Consumer c(ClockMode::kLockstep);
  bool weight_on = true;  // the compensation is needed only while the weight is not zero
  c.join.need(c.state);
  c.join.need(c.ref);
  c.join.need(c.comp, [&](std::uint64_t) { return weight_on; });
  for (std::uint64_t k = 0; k < 3; ++k) ASSERT_TRUE(c.ref.offer(at(k), 1));  // ahead
  ASSERT_TRUE(c.state.offer(at(0), 2));
  EXPECT_EQ(c.advance(0), 0);
  EXPECT_TRUE(c.ran.empty());
  EXPECT_EQ(c.join.waitingFor(), "Compensation");
  ASSERT_TRUE(c.comp.offer(at(1), 3));  // step 1's arrives before step 0's: nothing runs
  c.advance(0);
  EXPECT_TRUE(c.ran.empty());
  ASSERT_TRUE(c.comp.offer(at(0), 4));
  ASSERT_TRUE(c.state.offer(at(1), 5));
  c.advance(0);
  EXPECT_EQ(c.ran, (std::vector<std::uint64_t>{0, 1}));
  EXPECT_EQ(c.join.next(), 2u);
  // Weight zero: step 2 runs without a compensation (none used).
  weight_on = false;
  ASSERT_TRUE(c.state.offer(at(2), 6));
  c.advance(0);
  ASSERT_EQ(c.ran.size(), 3u);
  EXPECT_EQ(c.comp_used.back(), nullptr);
  EXPECT_EQ(c.join.waitingFor(), "PlantState Reference");
  // The inputs moved their floor with the steps: a repeat of a done step is stale.
  EXPECT_FALSE(c.state.offer(at(1), 7));
  EXPECT_EQ(c.join.uses(c.comp).exact, 2u);
}

// Lockstep at weight zero: the compensation is not needed, yet the step waits while the
// compensator is more than `lag` steps behind (a stale sample still proves its progress).
TEST(RuntimeJoinLockstep, AnUnneededInputBoundedByLagHoldsTheStepsTooFarAheadOfIt) {
  Consumer c(ClockMode::kLockstep);
  c.join.need(c.state);
  c.join.need(c.comp, [](std::uint64_t) { return false; });
  c.join.bound(c.comp, 3);
  for (std::uint64_t k = 0; k < 8; ++k) ASSERT_TRUE(c.state.offer(at(k), 1));
  c.advance(0);
  EXPECT_EQ(c.ran, (std::vector<std::uint64_t>{0, 1, 2, 3}));  // step 4 needs comp(1)
  EXPECT_EQ(c.join.waitingFor(), "Compensation(1)");
  EXPECT_FALSE(c.comp.offer(at(0), 2));  // stale: step 0 is done, but it is progress
  c.advance(0);
  EXPECT_EQ(c.join.next(), 4u);
  EXPECT_FALSE(c.comp.offer(at(2), 3));
  c.advance(0);
  EXPECT_EQ(c.join.next(), 6u);  // comp(2) admits steps 4 and 5
  EXPECT_EQ(c.comp_used.back(), nullptr);
  EXPECT_EQ(c.join.waitingFor(), "Compensation(3)");
  // Real time ignores the bound.
  Consumer r(ClockMode::kRealtime);
  r.join.need(r.state);
  r.join.need(r.comp, [](std::uint64_t) { return false; });
  r.join.bound(r.comp, 3);
  r.join.trigger(r.state);
  ASSERT_TRUE(r.state.offer(at(7), 1));
  r.advance(0);
  EXPECT_EQ(r.ran, (std::vector<std::uint64_t>{7}));
}

// Real time, the MPC's rules: the state starts step k; the compensation is waited for
// 200 us, an older one is used while at most 3 steps old, then none (plain MPC).
struct Realtime : Consumer {
  Realtime() : Consumer(ClockMode::kRealtime) {
    join.need(state);
    join.need(ref);
    runtime::Staleness rt;
    rt.wait_ns = 200000;
    rt.max_age = 3;
    rt.optional = true;
    join.need(comp, nullptr, rt);
    join.trigger(state);
  }
};

TEST(RuntimeJoinRealtime, AnOnTimeCompensationRunsTheStepWithoutATimer) {
  Realtime c;
  ASSERT_TRUE(c.ref.offer(at(0), 0));
  ASSERT_TRUE(c.state.offer(at(0), 10 * kMs));
  // Waiting, but it has never been late: no precise wake asked for (it costs a wake-up).
  EXPECT_EQ(c.advance(10 * kMs), 0);
  EXPECT_TRUE(c.ran.empty());
  ASSERT_TRUE(c.comp.offer(at(0, 1.0), 10 * kMs + 50000));
  c.advance(10 * kMs + 50000);
  ASSERT_EQ(c.ran, std::vector<std::uint64_t>{0});
  ASSERT_NE(c.comp_used[0], nullptr);
  EXPECT_EQ(c.comp_used[0]->value, 1.0);
  EXPECT_EQ(c.join.uses(c.comp).exact, 1u);
  EXPECT_EQ(c.join.uses(c.comp).waited, 1u);
}

TEST(RuntimeJoinRealtime, ALateCompensationIsReplacedByAnOlderOneThenByNone) {
  Realtime c;
  ASSERT_TRUE(c.comp.offer(at(0, 7.0), 0));
  for (std::uint64_t k = 0; k < 10; ++k) ASSERT_TRUE(c.ref.offer(at(k), 0));
  // Step 1: the compensation does not come; state 2 supersedes the waiting step 1 ...
  ASSERT_TRUE(c.state.offer(at(1), 1 * kMs));
  EXPECT_EQ(c.advance(1 * kMs), 0);
  ASSERT_TRUE(c.state.offer(at(2), 2 * kMs));
  // ... and from now on the wait has a precise deadline.
  EXPECT_EQ(c.advance(2 * kMs), 2 * kMs + 200000);
  EXPECT_EQ(c.join.superseded(), 1u);
  c.advance(2 * kMs + 200000);  // the deadline: step 2 runs with the compensation of step 0
  ASSERT_EQ(c.ran, std::vector<std::uint64_t>{2});
  ASSERT_NE(c.comp_used.back(), nullptr);
  EXPECT_EQ(c.comp_used.back()->value, 7.0);
  EXPECT_EQ(c.join.uses(c.comp).older, 1u);
  // Step 5: 5 steps old > 3: plain MPC (none), one episode however long it lasts.
  for (std::uint64_t k : {5u, 6u}) {
    ASSERT_TRUE(c.state.offer(at(k), static_cast<std::int64_t>(k) * kMs));
    const std::int64_t wake = c.advance(static_cast<std::int64_t>(k) * kMs);
    EXPECT_EQ(wake, static_cast<std::int64_t>(k) * kMs + 200000);
    c.advance(wake);
    EXPECT_EQ(c.comp_used.back(), nullptr);
  }
  EXPECT_EQ(c.join.uses(c.comp).none, 2u);
  EXPECT_EQ(c.join.uses(c.comp).episodes, 1u);
  // It returns on time: exact again, and no precise deadline for the next step.
  ASSERT_TRUE(c.state.offer(at(7), 7 * kMs));
  ASSERT_TRUE(c.comp.offer(at(7, 9.0), 7 * kMs + 10000));
  c.advance(7 * kMs + 10000);
  EXPECT_EQ(c.comp_used.back()->value, 9.0);
  ASSERT_TRUE(c.state.offer(at(8), 8 * kMs));
  EXPECT_EQ(c.advance(8 * kMs), 0);
}

TEST(RuntimeJoinRealtime, AStepWithoutAnyReferenceWaitsAndTheNewestOneStandsInForAMissingOne) {
  Realtime c;
  ASSERT_TRUE(c.state.offer(at(4), kMs));
  ASSERT_TRUE(c.comp.offer(at(4), kMs));
  c.advance(kMs);
  EXPECT_TRUE(c.ran.empty());  // no reference at all: required, so the step waits
  ASSERT_TRUE(c.ref.offer(at(2), kMs));  // older than the step
  c.advance(kMs);
  EXPECT_EQ(c.ran, std::vector<std::uint64_t>{4});
  EXPECT_EQ(c.join.uses(c.ref).older, 1u);
  // Nothing new: nothing more runs.
  c.advance(2 * kMs);
  EXPECT_EQ(c.ran.size(), 1u);
}

// A consumer starved for longer than its window (256 steps: a paused process, a loaded
// machine) goes on with the loop's newest state once it runs again, and the state of the
// run's end still ends it.
TEST(RuntimeJoinRealtime, AConsumerStarvedForLongerThanItsWindowCatchesUpWithTheLoop) {
  Realtime c;
  for (std::uint64_t k = 0; k < 100; ++k) ASSERT_TRUE(c.ref.offer(at(k), 0));
  ASSERT_TRUE(c.state.offer(at(0), 0));
  ASSERT_TRUE(c.comp.offer(at(0), 0));
  c.advance(0);
  ASSERT_EQ(c.ran, std::vector<std::uint64_t>{0});
  // Steps 1..599 were lost while it was starved; state 600 arrives, 600 ms on.
  ASSERT_TRUE(c.ref.offer(at(600), 600 * kMs));
  ASSERT_TRUE(c.state.offer(at(600), 600 * kMs));
  ASSERT_TRUE(c.comp.offer(at(600), 600 * kMs));
  c.advance(600 * kMs);
  EXPECT_EQ(c.ran, (std::vector<std::uint64_t>{0, 600}));
  EXPECT_EQ(c.join.uses(c.ref).exact, 2u);
  EXPECT_EQ(c.state.windowMoves(), 1u);
  EXPECT_FALSE(c.state.offer(at(1001), 601 * kMs));  // beyond the final state (N = 1000)
  // A forged state far beyond the reader's clock neither runs a step nor moves the window.
  EXPECT_FALSE(c.state.offer(at(950), 602 * kMs));
  c.advance(602 * kMs);
  EXPECT_EQ(c.ran, (std::vector<std::uint64_t>{0, 600}));
  EXPECT_EQ(c.state.windowMoves(), 1u);
}

TEST(RuntimePlantGoneWatch, EndsOnlyAfterTheLastStepWithNoPlantForTheWholeGrace) {
  using namespace std::chrono_literals;
  runtime::PlantGoneWatch watch(2s);
  const auto t0 = runtime::PlantGoneWatch::Clock::now();
  EXPECT_FALSE(watch.update(false, 0, t0));  // plant gone before the last step: a restart may come
  EXPECT_FALSE(watch.update(false, 0, t0 + 60s));
  EXPECT_FALSE(watch.update(true, 1, t0 + 61s));  // last step done, plant still there
  EXPECT_FALSE(watch.update(true, 0, t0 + 62s));  // no writer: only after the grace
  EXPECT_FALSE(watch.update(true, 0, t0 + 63s));
  EXPECT_FALSE(watch.update(true, 1, t0 + 63500ms));  // a writer back restarts the grace
  EXPECT_FALSE(watch.update(true, 0, t0 + 64s));
  EXPECT_FALSE(watch.update(true, 0, t0 + 65s));
  EXPECT_TRUE(watch.update(true, 0, t0 + 66s));
}

}  // namespace
}  // namespace uvms::runtime_test
