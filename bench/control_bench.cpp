// Benchmarks of the control hot path: the MPC law, one estimator update, one compensator
// step (estimator + fuzzy) and the whole control step (Controller::step).
#include <benchmark/benchmark.h>

#include <uvms/control/rmpf.hpp>

namespace {

using uvms::control::Reference;
using uvms::plant::State;
using uvms::plant::Vec4;

// A generic non-degenerate state [m, m, rad, rad] / [m/s, m/s, rad/s, rad/s] and a reference
// near it, so the fuzzy engine fires several rules.
State sampleState() {
  State x;
  x.q << 0.3, -1.2, 0.4, 1.1;
  x.qd << 0.2, -0.1, 0.3, -0.5;
  return x;
}

Reference sampleReference() {
  Reference r;
  r.q << 0.4, -1.0, 0.5, 0.9;
  r.qd << 0.1, 0.1, 0.2, -0.2;
  r.qdd << 0.05, -0.02, 0.1, 0.0;
  return r;
}

uvms::rmpf::CompensationConfig sampleConfig() {
  uvms::rmpf::CompensationConfig c;
  c.estimator.gain = uvms::plant::Vec4::Constant(640.0);  // about 20 rad/s (docs/control.md)
  return c;
}

void BM_MpcLaw(benchmark::State& st) {
  const auto config = sampleConfig();
  const uvms::mpc::MpcLaw law(config.nominal, config.prediction_time);
  uvms::mpc::Workspace ws;
  State x = sampleState();
  const Reference r = sampleReference();
  Vec4 tau;
  for (auto _ : st) {
    benchmark::DoNotOptimize(x.q.data());
    law.compute(x, r, tau, ws);
    benchmark::DoNotOptimize(tau.data());
  }
}
BENCHMARK(BM_MpcLaw);

void BM_EstimatorUpdate(benchmark::State& st) {
  const auto config = sampleConfig();
  const uvms::mpc::MpcLaw law(config.nominal, config.prediction_time);
  uvms::plant::Mat4 M0;
  law.model().massMatrix(Vec4::Zero(), config.nominal.params.link_mass, M0);
  uvms::estimator::PerturbationEstimator est(config.estimator, law.k1(), law.k2(), M0);
  uvms::mpc::Workspace ws;
  const State x = sampleState();
  const Reference r = sampleReference();
  Vec4 tau;
  law.compute(x, r, tau, ws);  // M^ factorised once, as the control step hands it over
  Vec4 e = x.q - r.q;
  const Vec4 ed = x.qd - r.qd;
  for (auto _ : st) {
    benchmark::DoNotOptimize(e.data());
    // Something unapplied and withheld every step: the shadow error works every time.
    est.update(e, ed, ws.model.M, ws.model.llt, Vec4::Constant(5.0),
               uvms::control::Actuation{Vec4::Zero(), Vec4::Constant(1.0), false}, 1e-3);
    const Vec4 estimate = est.estimate(ws.model.M);
    benchmark::DoNotOptimize(estimate.data());
  }
}
BENCHMARK(BM_EstimatorUpdate);

void BM_CompensatorStep(benchmark::State& st) {
  const auto config = sampleConfig();
  const uvms::mpc::MpcLaw law(config.nominal, config.prediction_time);
  uvms::rmpf::Compensator comp(config);
  comp.reset();
  uvms::mpc::Workspace ws;
  State x = sampleState();
  const Reference r = sampleReference();
  Vec4 tau;
  law.compute(x, r, tau, ws);
  uvms::rmpf::Compensation out;
  for (auto _ : st) {
    benchmark::DoNotOptimize(x.q.data());
    comp.step(x, r, uvms::control::Actuation{}, ws.model, 1.0, 1e-3, out);
    benchmark::DoNotOptimize(out.total.data());
  }
}
BENCHMARK(BM_CompensatorStep);

void BM_ControlStep(benchmark::State& st) {
  uvms::rmpf::Controller controller(sampleConfig());
  State x = sampleState();
  const Reference r = sampleReference();
  uvms::rmpf::ControlOutput out;
  for (auto _ : st) {
    benchmark::DoNotOptimize(x.q.data());
    controller.step(x, r, uvms::control::Actuation{}, 1.0, 1e-3, out);
    benchmark::DoNotOptimize(out.tau.data());
  }
}
BENCHMARK(BM_ControlStep);

}  // namespace
