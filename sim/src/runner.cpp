#include <uvms/sim/runner.hpp>

#include <cmath>
#include <stdexcept>

namespace uvms::sim {

namespace {
bool finite(const Vec4& v) { return v.allFinite(); }
}  // namespace

RunResult runInProcess(const Scenario& scenario, const ModePlan& plan, SampleSink& sink) {
  const double dt = scenario.dt;
  const long n = scenario.steps();
  if (!(dt > 0.0) || n < 1) throw std::invalid_argument("scenario: dt and duration must be > 0");

  DisturbanceSchedule schedule;
  if (std::string err = scenario.buildSchedule(schedule); !err.empty())
    throw std::invalid_argument(err);

  // Mode switches as step indices, checked once so the loop only compares integers.
  std::vector<long> switch_steps;
  switch_steps.reserve(plan.switches.size());
  double previous = 0.0;
  for (const auto& sw : plan.switches) {
    if (!(std::isfinite(sw.time) && sw.time >= previous))
      throw std::invalid_argument("mode_plan: times must be finite, >= 0 and non-decreasing");
    previous = sw.time;
    switch_steps.push_back(std::lround(sw.time / dt));
  }
  const long blend_steps = std::lround(scenario.blend_time / dt);

  plant::Plant plant(scenario.plant, scenario.plant_options);
  rmpf::Controller controller(scenario.controller);
  plant::State x = scenario.initial;
  control::Reference r;
  rmpf::ControlOutput out;
  rmpf::BlendRamp ramp;  // weight 0 (MPC) until the first switch
  Mode mode = Mode::kMpc;
  std::size_t next = 0;
  Sample s;

  RunResult result;
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    while (next < switch_steps.size() && switch_steps[next] <= k) {
      const double target = plan.switches[next].mode == Mode::kRmpf ? 1.0 : 0.0;
      if (k == 0)
        ramp = rmpf::BlendRamp{target, target, 0, 0};
      else
        ramp = rmpf::BlendRamp{ramp.at(k), target, k, blend_steps};
      mode = plan.switches[next].mode;
      ++next;
    }
    const double w = ramp.at(k);
    scenario.reference.evaluate(t, r);
    const Vec4 d = schedule.at(t);
    controller.step(x, r, w, dt, out);

    s.step = k;
    s.t = t;
    s.q = x.q;
    s.qd = x.qd;
    s.q_d = r.q;
    s.qd_d = r.qd;
    s.tau = out.tau;
    s.tau_mpc = out.tau_mpc;
    s.delta_est = out.compensation.delta_est;
    s.rho = out.compensation.rho;
    s.u_fuzzy = out.compensation.u_fuzzy;
    s.disturbance = d;
    s.weight = w;
    s.mode = mode;
    sink.consume(s);
    result.steps = k + 1;

    if (!finite(out.tau)) {
      result.finite = false;
      break;
    }
    plant.step(x, t, dt, out.tau, d);
    if (!finite(x.q) || !finite(x.qd)) {
      result.finite = false;
      break;
    }
  }
  result.final_state = x;
  return result;
}

}  // namespace uvms::sim
