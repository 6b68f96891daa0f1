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
::uvms::ActuatorCommand cmd(std::uint64_t k, ::uvms::Mode mode = ::uvms::MODE_MPC, double weight = 0.0) {
  ::uvms::ActuatorCommand c;
  c.step(k);
  c.mode(mode);
  c.weight(weight);
  return c;
}
::uvms::DisturbanceApplied dist(std::uint64_t k) {
  ::uvms::DisturbanceApplied d;
  d.step(k);
  return d;
}
::uvms::Compensation comp(std::uint64_t k) {
  ::uvms::Compensation c;
  c.step(k);
  return c;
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
      feed(j, ref(k + 1));  // the reference and the disturbance run one step ahead
      feed(j, dist(k + 1));
      feed(j, state(k));
      feed(j, cmd(k));
    }
    j.finish();
    ASSERT_FALSE(rows.steps.empty()) << first;
    EXPECT_EQ(rows.steps.front(), static_cast<long>(first) + 1) << "the first sample was ref(first+1)";
    EXPECT_EQ(rows.steps.back(), static_cast<long>(first) + 499);
    EXPECT_EQ(j.counters().joined_at, static_cast<long>(first) + 1);
    EXPECT_EQ(j.counters().skipped_rows, 0) << first;
  }
}

// A recording joined mid-run of an RMPF run: the first states arrive before any command (the
// tool's command reader matched later). Those rows are skipped, not written with a held
// default (mode mpc, weight 0): the first row is the first one with its command.
TEST(StepJoiner, RealtimeLateJoinBeginsWithARowThatHasItsCommand) {
  struct Modes final : sim::SampleSink {
    std::vector<sim::Sample> rows;
    void consume(const sim::Sample& s) override { rows.push_back(s); }
  } rows;
  JoinOptions o;
  o.clock = Clock::kRealtime;
  StepJoiner j(o, rows);
  const std::uint64_t first = 60000, commands_from = first + 20;
  for (std::uint64_t k = first; k < first + 400; ++k) {
    feed(j, ref(k));
    feed(j, dist(k));
    feed(j, state(k));
    if (k >= commands_from) {
      feed(j, comp(k));
      feed(j, cmd(k, ::uvms::MODE_RMPF, 1.0));
    }
  }
  j.finish();
  ASSERT_FALSE(rows.rows.empty());
  EXPECT_EQ(rows.rows.front().step, static_cast<long>(commands_from));
  for (const auto& r : rows.rows) {
    EXPECT_EQ(r.mode, sim::Mode::kRmpf) << r.step;
    EXPECT_EQ(r.weight, 1.0) << r.step;
  }
  EXPECT_EQ(j.counters().skipped_rows, static_cast<long>(commands_from - first));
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
