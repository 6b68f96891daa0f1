#include <uvms/control/rmpf.hpp>

#include <algorithm>

namespace uvms::rmpf {

namespace {

// The gains come from the MPC law so the estimator's alpha (eq. 35) always matches the
// loop it estimates for (and t_d is validated in one place).
estimator::PerturbationEstimator makeEstimator(const CompensationConfig& config) {
  const mpc::MpcLaw law(config.nominal, config.prediction_time);
  control::Mat4 M0;
  law.model().massMatrix(control::Vec4::Zero(), config.nominal.params.link_mass, M0);
  return estimator::PerturbationEstimator(config.estimator, law.k1(), law.k2(), M0);
}

}  // namespace

Compensator::Compensator(const CompensationConfig& config)
    : config_(config),
      model_(config.nominal.params),
      estimator_(makeEstimator(config)),
      fuzzy_(config.fuzzy) {}

void Compensator::reset() { estimator_.reset(); }

void Compensator::step(const plant::State& x, const Reference& r,
                       const control::Actuation& previous, const plant::Workspace& nominal,
                       double weight, double dt, Compensation& out) {
  const Vec4 e = x.q - r.q;
  const Vec4 ed = x.qd - r.qd;
  const estimator::Vec8& z = estimator_.observe(e, ed, previous);
  // Step k's output uses the estimate before this step's update.
  out.delta_est = estimator_.estimate(nominal.M);
  if (config_.fuzzy.input == fuzzy::FuzzyInput::kPerturbationError)
    fuzzy_.compute(z.head<4>(), z.tail<4>(), out.delta_est, out.rho, out.u_fuzzy);
  else
    fuzzy_.compute(e, ed, out.delta_est, out.rho, out.u_fuzzy);
  out.total = out.delta_est + out.u_fuzzy;
  // How this step's command departs from eq. 29's tau_MPC - delta_est, the loop the estimator
  // is designed in: (1 - w) of the estimate left out, w of the fuzzy term added. Both go to
  // the shadow error, so the estimate converges to the perturbation whatever the blend and
  // the fuzzy term do (docs/control.md §3).
  const double w = std::clamp(weight, 0.0, 1.0);
  const Vec4 unapplied = -(1.0 - w) * out.delta_est + w * out.u_fuzzy;
  estimator_.integrate(nominal.M, nominal.llt, unapplied, dt);
}

void Compensator::step(const plant::State& x, const Reference& r,
                       const control::Actuation& previous, double weight, double dt,
                       Compensation& out) {
  // Same call as MpcLaw::compute makes, so M^ (and its factor) is bitwise the one the
  // in-process controller would hand over.
  model_.evaluate(x.q, x.qd, config_.nominal.params.link_mass, ws_);
  step(x, r, previous, ws_, weight, dt, out);
}

Vec4 combine(const Vec4& tau_mpc, const Compensation& compensation, double weight) {
  return tau_mpc - weight * compensation.total;
}

double BlendRamp::at(long step) const {
  if (step < start_step) return from;
  if (steps <= 0) return to;
  const long elapsed = step - start_step;
  if (elapsed >= steps) return to;
  return from + (to - from) * (static_cast<double>(elapsed) / static_cast<double>(steps));
}

Controller::Controller(const CompensationConfig& config)
    : mpc_(config.nominal, config.prediction_time), compensator_(config) {}

void Controller::reset() { compensator_.reset(); }

void Controller::step(const plant::State& x, const Reference& r,
                      const control::Actuation& previous, double weight, double dt,
                      ControlOutput& out) {
  mpc_.compute(x, r, out.tau_mpc, mpc_ws_);
  compensator_.step(x, r, previous, mpc_ws_.model, weight, dt, out.compensation);
  out.tau = combine(out.tau_mpc, out.compensation, weight);
  out.weight = weight;
}

}  // namespace uvms::rmpf
