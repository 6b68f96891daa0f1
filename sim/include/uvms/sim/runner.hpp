#pragma once
/// @file The in-process closed loop: reference, disturbance, controller and plant stepped
/// in one thread, one sample per step.
#include <uvms/sim/scenario.hpp>

namespace uvms::sim {

/// Everything about step k. All vectors size 4, generalised coordinates
/// [X, Z, pitch, link]; positions [m, m, rad, rad], forces [N, N, N m, N m].
struct Sample {
  long step = 0;
  double t = 0.0;  ///< k dt [s]
  Vec4 q = Vec4::Zero();
  Vec4 qd = Vec4::Zero();
  Vec4 q_d = Vec4::Zero();   ///< reference position
  Vec4 qd_d = Vec4::Zero();  ///< reference velocity
  Vec4 tau = Vec4::Zero();   ///< the controller's command for [t, t + dt)
  Vec4 tau_applied = Vec4::Zero();  ///< what the actuators applied over [t, t + dt)
  bool held = false;  ///< the plant's fail-safe hold drove the step, not the command
  Vec4 tau_mpc = Vec4::Zero();
  Vec4 delta_est = Vec4::Zero();
  Vec4 rho = Vec4::Zero();
  Vec4 u_fuzzy = Vec4::Zero();
  Vec4 disturbance = Vec4::Zero();  ///< applied over [t, t + dt)
  double weight = 0.0;              ///< share of the compensation applied
  Mode mode = Mode::kMpc;           ///< mode of the latest switch in force
};

class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void consume(const Sample& sample) = 0;
};

class NullSink final : public SampleSink {
 public:
  void consume(const Sample&) override {}
};

/// Forwards every sample to two sinks.
class TeeSink final : public SampleSink {
 public:
  TeeSink(SampleSink& a, SampleSink& b) : a_(a), b_(b) {}
  void consume(const Sample& s) override {
    a_.consume(s);
    b_.consume(s);
  }

 private:
  SampleSink& a_;
  SampleSink& b_;
};

struct RunResult {
  long steps = 0;         ///< samples emitted
  bool finite = true;     ///< false: stopped at the first non-finite state or command
  plant::State final_state;  ///< state at t = steps * dt
};

/// tau clamped to +-limit element-wise: what actuators with these limits apply.
Vec4 saturate(const Vec4& tau, const Vec4& limit);

/// Runs k = 0 .. N-1 (N = scenario.steps()): t_k = k dt, r = reference(t_k),
/// d = disturbances(t_k), w from the plan, Controller::step, the command saturated to
/// scenario.safety.actuator_limit (as the plant service does), sink.consume(sample k),
/// Plant::step to t_{k+1}; what the saturation withheld goes back to the controller with
/// the next state, as PlantState carries it. The state at N dt is returned, not emitted. Throws
/// std::invalid_argument on an invalid disturbance or mode plan. Allocates nothing per step
/// (beyond what the sink does).
RunResult runInProcess(const Scenario& scenario, const ModePlan& plan, SampleSink& sink);

}  // namespace uvms::sim
