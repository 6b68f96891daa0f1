// The supervisor's health table without DDS: alive/progressing from heartbeats and from
// stream liveliness, losses counted, a paused loop is not a stall, tracking error.
#include <gtest/gtest.h>

#include "health.hpp"

namespace uvms::supervisor {
namespace {

constexpr std::int64_t kMs = 1000000;

/// One service's row of the parallel sequences.
struct Row {
  bool alive = false;
  bool progressing = false;
  double silent_s = 0.0;
  std::uint64_t losses = 0;
  std::uint64_t loop_steps = 0;
  std::uint64_t late = 0;
  double latency_p99_us = 0.0;
  std::string detail;
};

Row row(const ::uvms::HealthStatus& h, const char* name) {
  for (std::size_t i = 0; i < h.service().size(); ++i)
    if (std::string(h.service()[i].c_str()) == name)
      return Row{h.alive()[i],      h.progressing()[i], h.silent_s()[i],
                 h.losses()[i],     h.loop_steps()[i],  h.late()[i],
                 h.latency_p99_us()[i], h.detail()[i].c_str()};
  ADD_FAILURE() << "no row for " << name;
  return Row{};
}

HealthTable table() {
  return HealthTable({{"plant", LivenessSource::kHeartbeat}, {"mpc", LivenessSource::kStream}},
                     HealthWindows{1000 * kMs, 1000 * kMs});
}

TEST(HealthTable, NeverHeardIsNotAlive) {
  HealthTable t = table();
  ::uvms::HealthStatus h;
  t.evaluate(0, h);
  ASSERT_EQ(h.service().size(), 2u);
  EXPECT_FALSE(h.all_alive());
  EXPECT_FALSE(row(h, "plant").alive);
  EXPECT_LT(row(h, "plant").silent_s, 0.0);
  EXPECT_STREQ(row(h, "mpc").detail.c_str(), "never heard");
}

// The recorder is optional: a run without one is healthy, and once heard it is judged
// like any service (its heartbeat lost makes the table unhealthy).
TEST(HealthTable, AnOptionalServiceHasNoRowUntilHeardThenCounts) {
  HealthTable t({{"plant", LivenessSource::kHeartbeat}, {"recorder", LivenessSource::kHeartbeat, true}},
                HealthWindows{1000 * kMs, 1000 * kMs});
  ::uvms::HealthStatus h;
  t.heard("plant", 0, 1, ::uvms::SERVICE_RUNNING, "");
  t.plantStep(0, 1);
  t.evaluate(100 * kMs, h);
  EXPECT_TRUE(h.all_alive()) << t.unhealthy();
  ASSERT_EQ(h.service().size(), 1u);
  t.heard("recorder", 200 * kMs, 1, ::uvms::SERVICE_RUNNING, "");
  t.evaluate(300 * kMs, h);
  EXPECT_TRUE(h.all_alive()) << t.unhealthy();
  ASSERT_EQ(h.service().size(), 2u);
  EXPECT_TRUE(row(h, "recorder").alive);
  t.heard("plant", 1500 * kMs, 2, ::uvms::SERVICE_RUNNING, "");
  t.plantStep(1500 * kMs, 2);
  t.evaluate(1600 * kMs, h);  // recorder silent for 1.4 s
  EXPECT_FALSE(h.all_alive());
  EXPECT_FALSE(row(h, "recorder").alive);
}

TEST(HealthTable, HeartbeatAndStreamLivenessAndProgress) {
  HealthTable t = table();
  ::uvms::HealthStatus h;
  t.heard("plant", 0, 10, ::uvms::SERVICE_RUNNING, "");
  t.heard("mpc", 0, 9, ::uvms::SERVICE_RUNNING, "");
  t.writersAlive("mpc", 1);
  t.plantStep(0, 10);
  t.heard("someone_else", 0, 1, ::uvms::SERVICE_RUNNING, "");  // ignored
  t.evaluate(100 * kMs, h);
  EXPECT_TRUE(h.all_alive()) << t.unhealthy();
  EXPECT_EQ(h.service().size(), 2u);
  EXPECT_EQ(h.step(), 10u);

  // The loop keeps going (plant and its heartbeat advance), mpc's step does not: stalled.
  for (std::int64_t ms = 200; ms <= 1500; ms += 100) {
    t.plantStep(ms * kMs, static_cast<std::uint64_t>(ms));
    t.heard("plant", ms * kMs, static_cast<std::uint64_t>(ms), ::uvms::SERVICE_RUNNING, "");
  }
  t.evaluate(1500 * kMs, h);
  EXPECT_FALSE(h.all_alive());
  EXPECT_TRUE(row(h, "mpc").alive);
  EXPECT_FALSE(row(h, "mpc").progressing);
  EXPECT_STREQ(row(h, "mpc").detail.c_str(), "no progress");
  EXPECT_TRUE(row(h, "plant").progressing);
  EXPECT_NE(t.unhealthy().find("mpc"), std::string::npos);

  // Its writer's liveliness lost: not alive, one loss counted once.
  t.writersAlive("mpc", 0);
  t.evaluate(1600 * kMs, h);
  EXPECT_FALSE(row(h, "mpc").alive);
  EXPECT_EQ(row(h, "mpc").losses, 1u);
  t.evaluate(1700 * kMs, h);
  EXPECT_EQ(row(h, "mpc").losses, 1u);
  EXPECT_STREQ(row(h, "mpc").detail.c_str(), "liveliness lost");
}

TEST(HealthTable, SilentHeartbeatAndPausedLoop) {
  HealthTable t = table();
  ::uvms::HealthStatus h;
  t.heard("plant", 0, 5, ::uvms::SERVICE_RUNNING, "");
  t.heard("mpc", 0, 5, ::uvms::SERVICE_RUNNING, "");
  t.writersAlive("mpc", 1);
  t.plantStep(0, 5);
  // 5 s later nothing moved, but mpc is alive: a paused loop is not a stall of mpc...
  t.evaluate(5000 * kMs, h);
  EXPECT_TRUE(row(h, "mpc").progressing);
  // ...while the plant's heartbeat is 5 s old: lost.
  EXPECT_FALSE(row(h, "plant").alive);
  EXPECT_STREQ(row(h, "plant").detail.c_str(), "heartbeat lost");
  EXPECT_NEAR(row(h, "plant").silent_s, 5.0, 1e-9);
  // A service that said it stopped is not a fault.
  t.heard("plant", 5000 * kMs, 5, ::uvms::SERVICE_STOPPING, "");
  t.evaluate(5100 * kMs, h);
  EXPECT_TRUE(h.all_alive()) << t.unhealthy();
}

TEST(HealthTable, TrackingErrorAndStats) {
  HealthTable t = table();
  t.tracking(3, {1.0, 2.0, 0.5, 0.0}, {1.5, 1.0, 0.5, -0.25});
  t.tracking(4, {1.0, 2.0, 0.5, 0.0}, {1.1, 2.0, 0.5, 0.0});
  ::uvms::LoopStats ls;
  ls.service("plant");
  ls.steps(42);
  ls.late(3);
  ls.latency_p99_us(123.0);
  ls.rejected(10007);
  t.loopStats(ls);
  ::uvms::HealthStatus h;
  t.evaluate(0, h);
  EXPECT_NEAR(h.tracking_error()[0], 0.1, 1e-12);
  EXPECT_EQ(h.tracking_error()[1], 0.0);
  EXPECT_EQ(h.tracking_error_max()[0], 0.5);
  EXPECT_EQ(h.tracking_error_max()[1], 1.0);
  EXPECT_EQ(h.tracking_error_max()[3], 0.25);
  EXPECT_EQ(row(h, "plant").loop_steps, 42u);
  EXPECT_EQ(row(h, "plant").late, 3u);
  EXPECT_EQ(row(h, "plant").latency_p99_us, 123.0);
  ASSERT_EQ(h.rejected().size(), h.service().size());  // one column per service
  for (std::size_t i = 0; i < h.service().size(); ++i)
    EXPECT_EQ(h.rejected()[i], std::string(h.service()[i].c_str()) == "plant" ? 10007u : 0u) << i;
}

}  // namespace
}  // namespace uvms::supervisor
