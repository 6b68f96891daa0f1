// Declared inputs: what a vehicle accepts from a topic, what it refuses and why (counted,
// changing nothing).
#include <cmath>

#include <gtest/gtest.h>

#include <uvms/runtime/inputs.hpp>

#include "sample.hpp"

namespace uvms::runtime_test {
namespace {

using runtime::Reject;

TEST(RuntimeStepInput, HoldsTheWindowOfTheVehiclesProgressAndRefusesTheRestByReason) {
  runtime::StepInput<Sample> in("X", 8);
  EXPECT_TRUE(in.offer(at(0), 10));
  EXPECT_TRUE(in.offer(at(7), 11));
  EXPECT_FALSE(in.offer(at(8), 12));  // beyond floor + capacity: a far-future step
  EXPECT_FALSE(in.offer(at(1ull << 63), 13));
  EXPECT_FALSE(in.offer(at(7), 14));  // a second sample for a step held
  EXPECT_EQ(in.rejected().count(Reject::kOutOfWindow), 2u);
  EXPECT_EQ(in.rejected().count(Reject::kDuplicate), 1u);
  EXPECT_EQ(in.received(), 5u);
  EXPECT_EQ(in.accepted(), 2u);
  // A refused far-future sample did not become the newest (the real-time fallback).
  EXPECT_EQ(in.newest(), 7);
  EXPECT_EQ(in.arrival(7), 11);
  in.setFloor(5);
  EXPECT_FALSE(in.has(0));  // done and freed
  EXPECT_FALSE(in.offer(at(3), 15));
  EXPECT_EQ(in.rejected().count(Reject::kStale), 1u);
  EXPECT_TRUE(in.offer(at(12), 16));  // the window moved with the floor
  EXPECT_TRUE(in.has(12));
  EXPECT_TRUE(in.has(7));
  EXPECT_EQ(in.newest(), 12);
}

TEST(RuntimeStepInput, AStaleSampleNewerThanAnythingHeldStillServesAsTheNewest) {
  runtime::StepInput<Sample> in("Reference", 8);
  in.setFloor(100);  // the vehicle went on with older samples (real time)
  EXPECT_FALSE(in.offer(at(50, 1.0), 1));
  EXPECT_EQ(in.newest(), 50);
  ASSERT_NE(in.newestSample(), nullptr);
  EXPECT_EQ(in.newestSample()->value, 1.0);
  EXPECT_FALSE(in.offer(at(40, 2.0), 2));  // older than the newest: not even that
  EXPECT_EQ(in.newestSample()->value, 1.0);
}

TEST(RuntimeStepInput, TheRuleSetRefusesBeforeAnythingIsStored) {
  runtime::StepInput<Sample> in("X", 8);
  in.rules = [](const Sample& s) -> std::optional<Reject> {
    if (!std::isfinite(s.value)) return Reject::kNonFinite;
    if (std::abs(s.value) > 100.0) return Reject::kOutOfRange;
    return std::nullopt;
  };
  EXPECT_FALSE(in.offer(at(0, std::nan("")), 1));
  EXPECT_FALSE(in.offer(at(0, 1e9), 1));
  EXPECT_FALSE(in.has(0));
  EXPECT_FALSE(in.any());
  EXPECT_TRUE(in.offer(at(0, 5.0), 1));
  EXPECT_EQ(in.rejected().count(Reject::kNonFinite), 1u);
  EXPECT_EQ(in.rejected().count(Reject::kOutOfRange), 1u);
  EXPECT_EQ(in.rejected().total(), 2u);
  EXPECT_EQ(in.rejected().json().dump(), R"({"non_finite":1,"out_of_range":1})");
}

TEST(RuntimeEventInput, KeepsArrivalOrderAndRefusesBeyondItsCapacity) {
  runtime::EventInput<Sample> in("Requests", 2);
  EXPECT_TRUE(in.offer(at(5), 100));
  EXPECT_TRUE(in.offer(at(3), 200));
  EXPECT_FALSE(in.offer(at(9), 300));
  Sample s;
  std::int64_t t = 0;
  ASSERT_TRUE(in.pop(s, t));
  EXPECT_EQ(s.step(), 5u);
  EXPECT_EQ(t, 100);
  ASSERT_TRUE(in.pop(s, t));
  EXPECT_EQ(s.step(), 3u);
  EXPECT_FALSE(in.pop(s, t));
  EXPECT_EQ(in.rejected().count(Reject::kOutOfWindow), 1u);
}

TEST(RuntimeLatestInput, FollowsTheNewestStepOnly) {
  runtime::LatestInput<Sample> in("PlantState");
  EXPECT_FALSE(in.any());
  EXPECT_TRUE(in.offer(at(4), 1));
  EXPECT_FALSE(in.offer(at(4), 2));
  EXPECT_FALSE(in.offer(at(2), 3));
  EXPECT_TRUE(in.offer(at(9), 4));
  EXPECT_EQ(in.newest(), 9);
  EXPECT_EQ(in.newestArrival(), 4);
  EXPECT_EQ(in.rejected().count(Reject::kStale), 2u);
}

}  // namespace
}  // namespace uvms::runtime_test

namespace uvms::runtime_test {
namespace {

constexpr std::int64_t kMs = 1000000;  // one step of 1 ms

// Real time: a vehicle that joins a running loop (a late start, a restart) takes any step
// up to the final one until its first step anchors the window there.
TEST(RuntimeStepInput, InRealTimeTheFirstStepAnchorsTheWindowWhereverTheLoopIs) {
  runtime::StepInput<Sample> in("Reference", 8);
  in.followNewest(kMs);
  in.setLastStep(100000);
  EXPECT_TRUE(in.offer(at(5000), 1));
  EXPECT_TRUE(in.offer(at(5003), 2));
  EXPECT_TRUE(in.offer(at(12), 3));
  EXPECT_EQ(in.newest(), 5003);
  in.setFloor(5001, 10);  // the first step ran (5000)
  EXPECT_TRUE(in.has(5003));
  EXPECT_FALSE(in.has(5000));
  EXPECT_FALSE(in.has(12));  // far from where the loop is: dropped when the window was set
  EXPECT_FALSE(in.offer(at(5000), 4));  // done
  EXPECT_EQ(in.rejected().count(runtime::Reject::kStale), 1u);
}

// Real time: a vehicle starved for longer than its window (8 steps here) catches up with
// the loop: a sample beyond the window moves the window up to it when the reader's own
// clock says the loop can be there, instead of every later sample being refused for ever.
TEST(RuntimeStepInput, InRealTimeASampleBeyondTheWindowMovesTheWindowUpToIt) {
  runtime::StepInput<Sample> in("PlantState", 8);
  in.followNewest(kMs);
  in.setFloor(100, 0);
  EXPECT_TRUE(in.offer(at(103), 3 * kMs));
  EXPECT_TRUE(in.offer(at(120), 20 * kMs));  // 20 steps ahead of the floor, 20 ms later
  EXPECT_EQ(in.windowMoves(), 1u);
  EXPECT_EQ(in.floor(), 113u);
  EXPECT_TRUE(in.has(120));
  EXPECT_FALSE(in.has(103));  // passed over: abandoned
  EXPECT_EQ(in.newest(), 120);
  in.setFloor(121, 21 * kMs);  // step 120 ran
  EXPECT_TRUE(in.offer(at(121), 21 * kMs));
  EXPECT_TRUE(in.offer(at(128), 22 * kMs));
  EXPECT_EQ(in.rejected().total(), 0u);
  EXPECT_EQ(in.json().at("window_moves"), 1u);
}

// A forged far-future step (2^64-1, or finite but far beyond what the reader's clock allows)
// is refused whatever its values: it neither moves the window nor becomes the newest (the
// real-time fallback), and the real samples after it are taken as before.
TEST(RuntimeStepInput, InRealTimeAForgedFarFutureStepChangesNothing) {
  runtime::StepInput<Sample> in("Compensation", 8);
  in.followNewest(kMs);
  in.setLastStep(20000);
  in.setFloor(100, 0);
  EXPECT_TRUE(in.offer(at(100, 1.0), kMs));
  EXPECT_FALSE(in.offer(at(~std::uint64_t{0}, 9.0), kMs));
  EXPECT_FALSE(in.offer(at(5000, 9.0), kMs));      // finite, 4900 steps ahead after 1 ms
  EXPECT_FALSE(in.offer(at(100 + 9 + 2, 9.0), kMs));  // just beyond window + clock
  EXPECT_EQ(in.rejected().count(Reject::kOutOfWindow), 3u);
  EXPECT_EQ(in.windowMoves(), 0u);
  EXPECT_EQ(in.newest(), 100);
  ASSERT_NE(in.newestSample(), nullptr);
  EXPECT_EQ(in.newestSample()->value, 1.0);
  in.setFloor(101, kMs);
  EXPECT_TRUE(in.offer(at(101, 1.0), 2 * kMs));
  // Five seconds later (a stall of the reader) the loop is 5000 steps on: taken again.
  EXPECT_TRUE(in.offer(at(5101, 1.0), 5002 * kMs));
  EXPECT_EQ(in.newest(), 5101);
}

// A forged first sample taken before the first step (anything up to the final step is) does
// not survive the anchoring as the newest when it lies far beyond the window.
TEST(RuntimeStepInput, AFarFutureSampleTakenBeforeTheFirstStepIsNoFallbackAfterIt) {
  runtime::StepInput<Sample> in("Reference", 8);
  in.followNewest(kMs);
  in.setLastStep(20000);
  EXPECT_TRUE(in.offer(at(19000, 9.0), 1));
  EXPECT_TRUE(in.offer(at(3, 1.0), 2));
  in.setFloor(4, 3);  // step 3 ran
  EXPECT_EQ(in.newest(), -1);
  EXPECT_EQ(in.newestSample(), nullptr);
}

// Followers (the reference following the states) and folds (the status) have windows too:
// a forged 2^64-1 state no longer ends the follower, and the real stream goes on.
TEST(RuntimeLatestInput, RefusesAForgedFarFutureStepAndFollowsTheRealStream) {
  runtime::LatestInput<Sample> in("PlantState", 256);
  in.setLastStep(20000);
  in.followNewest(kMs);
  EXPECT_TRUE(in.offer(at(10), 0));
  EXPECT_FALSE(in.offer(at(~std::uint64_t{0}), kMs));
  EXPECT_FALSE(in.offer(at(20000), kMs));  // the final state, 19990 steps early
  EXPECT_TRUE(in.offer(at(11), kMs));
  EXPECT_EQ(in.newest(), 11);
  EXPECT_EQ(in.rejected().count(Reject::kOutOfWindow), 2u);
  // Lockstep: the window follows the newest step accepted.
  runtime::LatestInput<Sample> lockstep("PlantState", 4);
  EXPECT_TRUE(lockstep.offer(at(0), 0));
  EXPECT_FALSE(lockstep.offer(at(5), 0));
  EXPECT_TRUE(lockstep.offer(at(4), 0));
  EXPECT_TRUE(lockstep.offer(at(8), 0));
}

// Lockstep never moves the window (nothing may be passed over), and no clock takes a step
// past the run's final state.
TEST(RuntimeStepInput, LockstepRefusesBeyondTheWindowAndEveryClockBeyondTheFinalState) {
  runtime::StepInput<Sample> lockstep("PlantState", 8);
  lockstep.setLastStep(1000);
  EXPECT_FALSE(lockstep.offer(at(8), 1));
  EXPECT_TRUE(lockstep.offer(at(7), 2));
  EXPECT_EQ(lockstep.floor(), 0u);
  runtime::StepInput<Sample> realtime("PlantState", 8);
  realtime.followNewest(kMs);
  realtime.setLastStep(1000);
  EXPECT_TRUE(realtime.offer(at(1000), 1));  // the final state
  EXPECT_FALSE(realtime.offer(at(1001), 2));
  EXPECT_FALSE(realtime.offer(at(std::uint64_t{1} << 62), 3));
  EXPECT_EQ(realtime.rejected().count(runtime::Reject::kOutOfWindow), 2u);
  EXPECT_EQ(realtime.newest(), 1000);
}

}  // namespace
}  // namespace uvms::runtime_test
