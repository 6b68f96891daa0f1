// The loop must not allocate per step: a run twice as long makes exactly as many heap
// allocations (all of them set-up).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include <uvms/app/config.hpp>
#include <uvms/sim/runner.hpp>

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace uvms::sim {
namespace {

long allocationsOf(const Scenario& s, const ModePlan& plan) {
  NullSink sink;
  const long before = g_allocations.load();
  const RunResult r = runInProcess(s, plan, sink);
  const long after = g_allocations.load();
  EXPECT_TRUE(r.finite);
  return after - before;
}

TEST(RunnerAllocation, NoHeapAllocationPerStep) {
  Scenario s = config::loadScenarioFile(std::string(UVMS_SOURCE_DIR) + "/config/paper.json");
  const ModePlan plan{{ModeSwitch{0.0, Mode::kMpc}, ModeSwitch{0.5, Mode::kRmpf}}};
  s.duration = 1.0;
  const long short_run = allocationsOf(s, plan);
  s.duration = 2.0;
  const long long_run = allocationsOf(s, plan);
  EXPECT_GT(short_run, 0);  // the counter works: set-up does allocate
  EXPECT_EQ(short_run, long_run);
}

}  // namespace
}  // namespace uvms::sim
