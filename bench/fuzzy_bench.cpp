// Benchmarks of the fuzzy area: our exact Mamdani engine against fuzzylite 6 (same terms,
// rules and inputs), and the 4-axis compensator. The fuzzylite cases also report, as the
// counter max_abs_err, fuzzylite's largest deviation from our exact centroid on the input set.
#include <benchmark/benchmark.h>
#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <uvms/control/fuzzy.hpp>
#include <vector>

#include "fuzzylite_oracle.hpp"

namespace {

using uvms::fuzzy::EngineConfig;
using uvms::fuzzy::kTermNames;
using uvms::fuzzy::kTerms;
using uvms::fuzzy::MamdaniEngine;
using uvms::fuzzy::TermSet;

constexpr std::size_t kInputs = 1024;  // power of two: cheap wrap-around

struct Input {
  double e;
  double edot;
};

const std::vector<Input>& inputs() {
  static const std::vector<Input> v = [] {
    std::mt19937_64 rng(12345u);
    std::uniform_real_distribution<double> u(-1.1, 1.1);  // a little clamping too
    std::vector<Input> out(kInputs);
    for (Input& in : out) in = {u(rng), u(rng)};
    return out;
  }();
  return v;
}

using uvms::fuzzy::oracle::buildFuzzylite;

double evalFuzzylite(fl::Engine& engine, const Input& in) {
  engine.getInputVariable(0)->setValue(in.e);
  engine.getInputVariable(1)->setValue(in.edot);
  engine.process();
  return engine.getOutputVariable(0)->getValue();
}

void BM_FuzzyExact(benchmark::State& state) {
  const MamdaniEngine engine(EngineConfig::paperDefault());
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const Input& x = in[i++ & (kInputs - 1)];
    benchmark::DoNotOptimize(engine.evaluate(x.e, x.edot));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_FuzzyExact);

void BM_Fuzzylite(benchmark::State& state) {
  const EngineConfig config = EngineConfig::paperDefault();
  const MamdaniEngine exact(config);
  auto engine = buildFuzzylite(config, static_cast<int>(state.range(0)));
  const auto& in = inputs();
  double max_err = 0.0;
  for (const Input& x : in) {
    max_err = std::max(max_err, std::abs(evalFuzzylite(*engine, x) - exact.evaluate(x.e, x.edot)));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(evalFuzzylite(*engine, in[i++ & (kInputs - 1)]));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["max_abs_err"] = max_err;
}
BENCHMARK(BM_Fuzzylite)->Arg(100)->Arg(1000);

void BM_FuzzyCompensator(benchmark::State& state) {
  const uvms::fuzzy::FuzzyCompensator comp(uvms::fuzzy::CompensatorConfig{});
  const auto& in = inputs();
  // e and edot of the four axes from consecutive input pairs, scaled to the default ranges.
  std::vector<uvms::fuzzy::Vec4> es(kInputs);
  std::vector<uvms::fuzzy::Vec4> eds(kInputs);
  for (std::size_t k = 0; k < kInputs; ++k) {
    for (int a = 0; a < 4; ++a) {
      const Input& x = in[(4 * k + static_cast<std::size_t>(a)) & (kInputs - 1)];
      es[k](a) = 0.5 * x.e;
      eds[k](a) = x.edot;
    }
  }
  const uvms::fuzzy::Vec4 delta(3.0, -2.0, 0.5, -0.7);
  uvms::fuzzy::Vec4 rho;
  uvms::fuzzy::Vec4 u;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & (kInputs - 1);
    comp.compute(es[k], eds[k], delta, rho, u);
    benchmark::DoNotOptimize(u.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_FuzzyCompensator);

}  // namespace
