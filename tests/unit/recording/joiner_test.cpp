// The step joiner of uvms-recorder and `uvmsctl record`, fed by hand (no DDS).
#include <gtest/gtest.h>

#include <vector>

#include <uvms/recording/joiner.hpp>
#include <uvms/recording/recorder.hpp>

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

// A real-time `uvmsctl record --duration 2 --timeout 5` from its start (t = 0).
constexpr std::int64_t kMsNs = 1000000;
struct EndOfRecording {
  static RecorderOptions options() {
    RecorderOptions o;
    o.join.clock = Clock::kRealtime;
    o.duration = std::chrono::milliseconds(2000);
    o.first_state_timeout = std::chrono::milliseconds(5000);
    return o;
  }
  Rows rows;
  RecorderOptions o = options();
  StepJoiner joiner{o.join, rows};
  RecordingEnd end{o};
  EndOfRecording() { end.start(0); }
};

// `uvmsctl record --duration 2` joining a busy loop whose command writer it discovers 3 s
// after the first state: the 2 s count from the first row, so the file holds 2 s of rows,
// not none; with no row at all it ends first_state_timeout after the first state.
TEST(RecordingEnd, TheDurationCountsFromTheFirstRowWritten) {
  EndOfRecording e;
  StepJoiner& j = e.joiner;
  RecordingEnd& end = e.end;
  const std::uint64_t first = 60000;
  std::int64_t first_row_ns = 0;
  for (std::uint64_t k = first; k < first + 6000; ++k) {
    const std::int64_t now = static_cast<std::int64_t>(k - first + 1) * kMsNs;  // 1 kHz from t = 1 ms
    feed(j, ref(k));
    feed(j, dist(k));
    feed(j, comp(k));
    if (k >= first + 3000) feed(j, cmd(k));
    feed(j, state(k));
    end.fed(true, now);
    const bool running = end.check(j, now) == RecordingEnd::State::kRunning;
    if (first_row_ns == 0 && j.counters().rows > 0) first_row_ns = now;
    if (!running) {
      EXPECT_GE(first_row_ns, 3000 * kMsNs);
      EXPECT_EQ(now, first_row_ns + 2000 * kMsNs) << "ended " << now / kMsNs << " ms after the first state";
      EXPECT_GE(j.counters().rows, 1950);
      return;
    }
  }
  ADD_FAILURE() << "never ended";
}

TEST(RecordingEnd, WithoutARowItEndsAtTheFirstStateTimeout) {
  EndOfRecording e;
  StepJoiner& j = e.joiner;
  RecordingEnd& end = e.end;
  for (std::uint64_t k = 1000; k < 9000; ++k) {
    const std::int64_t now = static_cast<std::int64_t>(k - 999) * kMsNs;
    feed(j, ref(k));
    feed(j, state(k));  // never a command: no row
    end.fed(true, now);
    if (end.check(j, now) != RecordingEnd::State::kRunning) {
      EXPECT_EQ(now, 5001 * kMsNs);  // the first state at 1 ms
      EXPECT_EQ(j.counters().rows, 0);
      return;
    }
  }
  ADD_FAILURE() << "never ended";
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
