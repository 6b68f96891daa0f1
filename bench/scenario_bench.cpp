// Whole in-process paper scenario (20 s at 1 ms, RMPF, null sink): the cost of one
// simulated second, reported as a real-time factor.
#include <benchmark/benchmark.h>

#include <uvms/app/config.hpp>
#include <uvms/sim/runner.hpp>

namespace {

void BM_PaperScenarioInProcess(benchmark::State& state) {
  const uvms::sim::Scenario scenario =
      uvms::config::loadScenarioFile(UVMS_SOURCE_DIR "/config/paper.json");
  const uvms::sim::ModePlan plan = uvms::sim::ModePlan::constant(uvms::sim::Mode::kRmpf);
  uvms::sim::NullSink sink;
  long steps = 0;
  for (auto _ : state) {
    const uvms::sim::RunResult r = uvms::sim::runInProcess(scenario, plan, sink);
    benchmark::DoNotOptimize(r.final_state.q.data());
    steps += r.steps;
  }
  // kIsIterationInvariantRate: simulated seconds per wall second = the real-time factor.
  state.counters["real_time_factor"] =
      benchmark::Counter(scenario.duration, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PaperScenarioInProcess)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
