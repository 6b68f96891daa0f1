// Refused samples per writer: the "monotone steps per writer" rule (WriterSteps, and an
// input that applies it) and the burst log (RefusalLog: one line per burst, bounded).
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <uvms/runtime/inputs.hpp>
#include <uvms/runtime/refusal_log.hpp>
#include <uvms/runtime/writer_steps.hpp>

#include "sample.hpp"

namespace uvms::runtime_test {
namespace {

using runtime::Reject;
using runtime::RefusalLog;
using runtime::WriterId;
using runtime::WriterSteps;

constexpr std::int64_t kMs = 1000000;

WriterId writer(std::uint32_t n) {
  WriterId w;
  w.bytes[0] = 0x01;
  w.bytes[1] = 0x0f;
  w.bytes[8] = static_cast<std::uint8_t>(n >> 8);
  w.bytes[9] = static_cast<std::uint8_t>(n);
  w.bytes[14] = 0x01;
  w.bytes[15] = 0x03;
  return w;
}

TEST(RuntimeWriterId, PrintsAsFastDdsPrintsAGuid) {
  EXPECT_EQ(writer(0x1234).str(), "01.0f.00.00.00.00.00.00.12.34.00.00|0.0.1.3");
  EXPECT_FALSE(WriterId{}.known());
  EXPECT_TRUE(writer(1).known());
}

TEST(RuntimeWriterSteps, AWriterMayNotGoBackExceptToStartOverAtStepZero) {
  WriterSteps t;
  const WriterId a = writer(1), b = writer(2);
  EXPECT_FALSE(t.backwards(a, 5));  // never heard: nothing to compare with
  t.accepted(a, 10);
  EXPECT_TRUE(t.backwards(a, 9));
  EXPECT_FALSE(t.backwards(a, 10));  // the same step is a duplicate, not a step back
  EXPECT_FALSE(t.backwards(a, 11));
  EXPECT_FALSE(t.backwards(b, 3));  // another writer (a restarted service: a new GUID)
  EXPECT_FALSE(t.backwards(a, 0));  // a republished start window
  t.accepted(a, 0);
  EXPECT_FALSE(t.backwards(a, 4));
  EXPECT_FALSE(t.backwards(WriterId{}, 1));  // unknown writer: the rule does not apply
}

TEST(RuntimeWriterSteps, AFloodOfWritersForgetsTheLeastRecentAndHoldsAFixedTable) {
  WriterSteps t;
  t.accepted(writer(0), 100);
  for (std::uint32_t n = 1; n < 10000; ++n) {
    t.accepted(writer(n), 50);
    t.accepted(writer(0), 100 + n);  // the real writer, heard all along, stays
  }
  EXPECT_EQ(t.size(), WriterSteps::kWriters);
  EXPECT_EQ(t.forgotten(), 9999u - (WriterSteps::kWriters - 1));
  EXPECT_TRUE(t.backwards(writer(0), 100));
  EXPECT_TRUE(t.backwards(writer(9999), 49));
  EXPECT_FALSE(t.backwards(writer(1), 49));  // forgotten
}

TEST(RuntimeInput, ASampleOlderThanItsWritersNewestIsRefusedAsNotMonotone) {
  runtime::EventInput<Sample> in("PlantState", 64);
  in.checkWriterSteps();
  const WriterId a = writer(1), b = writer(2);
  EXPECT_FALSE(in.admit(at(10), 1, a));
  EXPECT_EQ(in.admit(at(9), 2, a), Reject::kNotMonotone);
  EXPECT_FALSE(in.admit(at(9), 3, b));  // another writer's own stream
  EXPECT_FALSE(in.admit(at(11), 4, a));
  EXPECT_FALSE(in.admit(at(0), 5, a));  // starts over
  EXPECT_FALSE(in.admit(at(1), 6, a));
  EXPECT_EQ(in.rejected().count(Reject::kNotMonotone), 1u);
  EXPECT_EQ(in.accepted(), 5u);
  EXPECT_EQ(in.size(), 5u);  // the refused one changed nothing
}

TEST(RuntimeInput, ARefusedSampleNeverBecomesItsWritersNewestStep) {
  runtime::EventInput<Sample> in("PlantState", 64);
  in.checkWriterSteps();
  in.rules = [](const Sample& s) -> std::optional<Reject> {
    return std::isfinite(s.value) ? std::nullopt : std::optional<Reject>(Reject::kNonFinite);
  };
  const WriterId a = writer(1);
  EXPECT_FALSE(in.admit(at(1), 1, a));
  EXPECT_EQ(in.admit(at(50, std::nan("")), 2, a), Reject::kNonFinite);
  EXPECT_FALSE(in.admit(at(2), 3, a));  // 50 was refused: 1 is still its newest
}

TEST(RuntimeInput, WithoutTheRuleOrTheWriterNothingIsRefusedForItsOrder) {
  runtime::EventInput<Sample> off("X", 64);
  EXPECT_FALSE(off.admit(at(10), 1, writer(1)));
  EXPECT_FALSE(off.admit(at(9), 2, writer(1)));  // rule not declared for this input
  runtime::EventInput<Sample> on("X", 64);
  on.checkWriterSteps();
  EXPECT_TRUE(on.offer(at(10), 1));
  EXPECT_TRUE(on.offer(at(9), 2));  // no writer known (offer)
}

TEST(RuntimeStepInput, AStepBackThatIsStaleOrHeldKeepsThatReason) {
  runtime::StepInput<Sample> in("Reference", 16);
  in.checkWriterSteps();
  const WriterId a = writer(1);
  for (std::uint64_t k = 0; k <= 8; ++k) EXPECT_FALSE(in.admit(at(k), 1, a));
  in.setFloor(3);
  EXPECT_EQ(in.admit(at(1), 2, a), Reject::kStale);      // done: stale, as without the rule
  EXPECT_EQ(in.admit(at(5), 3, a), Reject::kDuplicate);  // held: a duplicate
  EXPECT_EQ(in.rejected().count(Reject::kNotMonotone), 0u);
  // Another writer sent 10; this one goes back to 9, a step the input neither did nor holds.
  EXPECT_FALSE(in.admit(at(10), 4, a));
  EXPECT_EQ(in.admit(at(9), 5, a), Reject::kNotMonotone);
  EXPECT_FALSE(in.has(9));
  // A reader that matched late got 5..8 first; the republished 0..4 starts over at 0.
  runtime::StepInput<Sample> late("Reference", 16);
  late.checkWriterSteps();
  for (std::uint64_t k = 5; k <= 8; ++k) EXPECT_FALSE(late.admit(at(k), 1, a));
  for (std::uint64_t k = 0; k <= 8; ++k) (void)late.admit(at(k), 2, a);
  for (std::uint64_t k = 0; k <= 8; ++k) EXPECT_TRUE(late.has(k)) << k;
}

TEST(RuntimeRefusalLog, OneWritersFloodIsOneLineAndOneSummary) {
  RefusalLog log;
  std::vector<RefusalLog::Line> lines;
  RefusalLog::Line line;
  const WriterId a = writer(7);
  std::int64_t t = 1000 * kMs;
  for (int i = 0; i < 10000; ++i, t += kMs / 2) {
    if (log.refused(a, "uvms/plant/state", 0, i % 2 ? Reject::kNonFinite : Reject::kOutOfWindow, t, line))
      lines.push_back(line);
    log.expire(t, lines);  // the loop's watch, here as often as a sample
  }
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].text.find("uvms/plant/state"), std::string::npos) << lines[0].text;
  EXPECT_NE(lines[0].text.find(a.str()), std::string::npos) << lines[0].text;
  EXPECT_NE(lines[0].text.find("out_of_window"), std::string::npos) << lines[0].text;
  log.expire(t + 999 * kMs, lines);
  EXPECT_EQ(lines.size(), 1u);  // not quiet for 1 s yet
  log.expire(t + 1000 * kMs, lines);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[1].text.find("10000 samples refused"), std::string::npos) << lines[1].text;
  EXPECT_NE(lines[1].text.find("non_finite 5000, out_of_window 5000"), std::string::npos) << lines[1].text;
  EXPECT_NE(lines[1].text.find(a.str()), std::string::npos) << lines[1].text;
  EXPECT_EQ(log.open(), 0u);
  EXPECT_TRUE(lines[0].warning);
  EXPECT_TRUE(lines[1].warning);
  // The writer starts again: a new burst. Late samples only (stale, duplicate: the timing
  // of a real-time loop) are logged at info, anything else they hold as a warning.
  EXPECT_TRUE(log.refused(a, "uvms/plant/state", 0, Reject::kStale, t + 2000 * kMs, line));
  EXPECT_FALSE(line.warning);
  EXPECT_EQ(log.opened(), 2u);
  EXPECT_FALSE(log.refused(a, "uvms/plant/state", 0, Reject::kDuplicate, t + 2001 * kMs, line));
  log.expire(t + 3001 * kMs, lines);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_FALSE(lines[2].warning) << lines[2].text;
  EXPECT_TRUE(log.refused(a, "uvms/plant/state", 0, Reject::kStale, t + 4000 * kMs, line));
  EXPECT_FALSE(log.refused(a, "uvms/plant/state", 0, Reject::kNotMonotone, t + 4001 * kMs, line));
  log.expire(t + 5001 * kMs, lines);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_TRUE(lines[3].warning) << lines[3].text;
}

TEST(RuntimeRefusalLog, ManyForgedWritersShareOneBurstBeyondTheTable) {
  RefusalLog::Options o;
  o.writers = 4;
  o.openings = 3;
  RefusalLog log(o);
  std::vector<RefusalLog::Line> lines;
  RefusalLog::Line line;
  std::int64_t t = 0;
  std::uint64_t refused = 0;
  for (std::uint32_t n = 0; n < 10000; ++n, t += kMs / 10) {  // 10 000 writers in 1 s
    ++refused;
    if (log.refused(writer(n), "uvms/control/compensation", 0, Reject::kOutOfRange, t, line)) lines.push_back(line);
  }
  // Three bursts of their own (the openings allowed per window), then one for the others.
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_NE(lines[3].text.find("other writers"), std::string::npos) << lines[3].text;
  EXPECT_LE(log.open(), 4u);
  log.expire(t, lines, true);
  ASSERT_EQ(lines.size(), 8u);
  std::uint64_t summed = 0;
  for (std::size_t i = 4; i < 8; ++i) {
    const auto at = lines[i].text.find(": ");
    ASSERT_NE(at, std::string::npos);
    summed += std::stoull(lines[i].text.substr(at + 2));
  }
  EXPECT_EQ(summed, refused);  // every refusal is in exactly one summary
  EXPECT_NE(lines[7].text.find("other writers"), std::string::npos) << lines[7].text;
  EXPECT_NE(lines[7].text.find("9997 samples"), std::string::npos) << lines[7].text;
}

TEST(RuntimeRefusalLog, WritersRotatingSlowerThanTheQuietTimeAreRateLimited) {
  // One forged writer a second for 100 s, each refusing once: openings are limited per
  // window (8 per 10 s), the rest counted as other writers: 2 lines per opening at most.
  RefusalLog log;
  std::vector<RefusalLog::Line> lines;
  RefusalLog::Line line;
  for (std::uint32_t n = 0; n < 100; ++n) {
    const std::int64_t t = static_cast<std::int64_t>(n) * 1100 * kMs / 10;  // 110 ms apart
    if (log.refused(writer(n), "uvms/plant/state", 0, Reject::kNonFinite, t, line)) lines.push_back(line);
    log.expire(t, lines);
  }
  log.expire(1000000 * kMs, lines, true);
  // 11 s of traffic: two windows of 8 openings, plus the other-writers bursts between them.
  EXPECT_LE(log.opened(), 2u * 8u + 4u);
  EXPECT_EQ(lines.size(), 2u * log.opened());
}

}  // namespace
}  // namespace uvms::runtime_test
