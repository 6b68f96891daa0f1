// Benchmarks of the plant hot path: one model evaluation, one forward-dynamics solve,
// one RK4 step of the true plant (mass variation, drag and gravity on).
#include <benchmark/benchmark.h>

#include "uvms/plant/model.hpp"

namespace {

using uvms::plant::Model;
using uvms::plant::Plant;
using uvms::plant::State;
using uvms::plant::Vec4;
using uvms::plant::Workspace;

// A generic non-degenerate state [m, m, rad, rad] and velocity [m/s, m/s, rad/s, rad/s].
State sampleState() {
  State x;
  x.q << 0.3, -1.2, 0.4, 1.1;
  x.qd << 0.2, -0.1, 0.3, -0.5;
  return x;
}

void BM_PlantModelEvaluate(benchmark::State& st) {
  const Model model;
  Workspace ws;
  State x = sampleState();
  for (auto _ : st) {
    benchmark::DoNotOptimize(x.q.data());
    model.evaluate(x.q, x.qd, 20.0, ws);
    benchmark::DoNotOptimize(ws.coriolis.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PlantModelEvaluate);

void BM_ForwardDynamics(benchmark::State& st) {
  const Model model;
  Workspace ws;
  State x = sampleState();
  Vec4 force;
  force << 10.0, -5.0, 2.0, 1.0;
  Vec4 qdd;
  for (auto _ : st) {
    benchmark::DoNotOptimize(x.q.data());
    model.forwardDynamics(x.q, x.qd, 20.0, force, qdd, ws);
    benchmark::DoNotOptimize(qdd.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ForwardDynamics);

void BM_PlantRk4Step(benchmark::State& st) {
  Plant plant;
  State x = sampleState();
  Vec4 tau;
  tau << 10.0, -5.0, 2.0, 1.0;
  const Vec4 dist = Vec4::Constant(0.5);
  double t = 0.0;
  for (auto _ : st) {
    plant.step(x, t, 1e-3, tau, dist);
    t += 1e-3;
    benchmark::DoNotOptimize(x.q.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PlantRk4Step);

}  // namespace
