#include <uvms/sim/runner.hpp>

#include <uvms/sim/mode_schedule.hpp>

#include <cmath>
#include <stdexcept>

namespace uvms::sim {

namespace {
bool finite(const Vec4& v) { return v.allFinite(); }
}  // namespace

Vec4 saturate(const Vec4& tau, const Vec4& limit) {
  return tau.cwiseMax(-limit).cwiseMin(limit);
}

namespace {
}  // namespace

RunResult runInProcess(const Scenario& scenario, const ModePlan& plan, SampleSink& sink) {
  const double dt = scenario.dt;
  const long n = scenario.steps();
  if (!(dt > 0.0) || n < 1) throw std::invalid_argument("scenario: dt and duration must be > 0");

  DisturbanceSchedule schedule;
  if (std::string err = scenario.buildSchedule(schedule); !err.empty())
    throw std::invalid_argument(err);

  // Mode switches as step indices, checked once so the loop only compares integers. The
  // rounding and the ramp live in mode_schedule.hpp, shared with the distributed services.
  const std::vector<long> switch_steps = planSwitchSteps(plan, dt);
  const long blend_steps = blendSteps(scenario.blend_time, dt);

  plant::Plant plant(scenario.plant, scenario.plant_options);
  rmpf::Controller controller(scenario.controller);
  plant::State x = scenario.initial;
  control::Reference r;
  rmpf::ControlOutput out;
  control::Actuation actuation;  // what the plant did with the previous command
  const Vec4& limit = scenario.safety.actuator_limit;
  rmpf::BlendRamp ramp;  // weight 0 (MPC) until the first switch
  Mode mode = Mode::kMpc;
  std::size_t next = 0;
  Sample s;

  RunResult result;
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    while (next < switch_steps.size() && switch_steps[next] <= k) {
      ramp = rampAfterSwitch(ramp, k, modeWeight(plan.switches[next].mode), blend_steps);
      mode = plan.switches[next].mode;
      ++next;
    }
    const double w = ramp.at(k);
    scenario.reference.evaluate(t, r);
    const Vec4 d = schedule.at(t);
    controller.step(x, r, actuation, w, dt, out);
    const Vec4 applied = saturate(out.tau, limit);

    s.step = k;
    s.t = t;
    s.q = x.q;
    s.qd = x.qd;
    s.q_d = r.q;
    s.qd_d = r.qd;
    s.tau = out.tau;
    s.tau_applied = applied;
    s.held = false;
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
    plant.step(x, t, dt, applied, d);
    actuation = control::Actuation{applied, out.tau - applied, false};
    if (!finite(x.q) || !finite(x.qd)) {
      result.finite = false;
      break;
    }
  }
  result.final_state = x;
  return result;
}

}  // namespace uvms::sim
