// The step joiner of uvms-recorder and `uvmsctl record`, fed by hand (no DDS).
#include <gtest/gtest.h>

#include <vector>

#include <uvms/recording/joiner.hpp>

namespace uvms::recording {
namespace {

struct Rows final : sim::SampleSink {
  std::vector<long> steps;
  void consume(const sim::Sample& s) override { steps.push_back(s.step); }
};

::uvms::PlantState state(std::uint64_t k) {
  ::uvms::PlantState s;
  s.step(k);
  s.t(static_cast<double>(k) * 1e-3);
  return s;
}
::uvms::Reference ref(std::uint64_t k) {
  ::uvms::Reference r;
  r.step(k);
  return r;
}

/// Feeds steps [from, to) the way a recorder's loop would: joinLate, accepts, add.
template <class Sample>
void feed(StepJoiner& j, const Sample& s) {
  j.joinLate(s.step());
  ASSERT_TRUE(j.accepts(s.step())) << s.step();
  j.add(s);
}

// A recorder started more than `window` (4096) steps into a real-time run must not record
// nothing: every sample would be beyond the window of a join that began at step 0.
TEST(StepJoiner, RealtimeRecorderJoiningARunningLoopStartsAtItsFirstSample) {
  for (std::uint64_t first : {200u, 3000u, 5000u, 100000u}) {
    Rows rows;
    JoinOptions o;
    o.clock = Clock::kRealtime;
    StepJoiner j(o, rows);
    for (std::uint64_t k = first; k < first + 500; ++k) {
      feed(j, ref(k + 1));  // the reference runs one step ahead
      feed(j, state(k));
    }
    j.finish();
    ASSERT_FALSE(rows.steps.empty()) << first;
    EXPECT_EQ(rows.steps.front(), static_cast<long>(first) + 1) << "the first sample was ref(first+1)";
    EXPECT_EQ(rows.steps.back(), static_cast<long>(first) + 499);
    EXPECT_EQ(j.counters().joined_at, static_cast<long>(first) + 1);
    EXPECT_EQ(j.counters().skipped_rows, 0) << first;
  }
}

TEST(StepJoiner, RealtimeRecorderFromTheStartIsNotMoved) {
  Rows rows;
  JoinOptions o;
  o.clock = Clock::kRealtime;
  StepJoiner j(o, rows);
  feed(j, ref(0));
  feed(j, ref(1));
  for (std::uint64_t k = 0; k < 300; ++k) {
    feed(j, state(k));
    feed(j, ref(k + 2));
  }
  j.finish();
  ASSERT_EQ(rows.steps.size(), 300u);
  EXPECT_EQ(rows.steps.front(), 0);
  EXPECT_EQ(j.counters().joined_at, 0);
  // Taken samples fix the start: a later jump does not move it again.
  EXPECT_FALSE(j.joinLate(100000));
}

TEST(StepJoiner, LockstepNeverJoinsLate) {
  Rows rows;
  JoinOptions o;
  o.clock = Clock::kLockstep;
  StepJoiner j(o, rows);
  EXPECT_FALSE(j.joinLate(5000));
  EXPECT_FALSE(j.accepts(5000));  // beyond the window: held back, as before
  EXPECT_EQ(j.next_step(), 0);
}

}  // namespace
}  // namespace uvms::recording
