#include <uvms/control/rmpf.hpp>

namespace uvms::rmpf {

namespace {

// The gains come from the MPC law so the estimator's alpha (eq. 35) always matches the
// loop it estimates for (and t_d is validated in one place).
estimator::PerturbationEstimator makeEstimator(const CompensationConfig& config) {
  const mpc::MpcLaw law(config.nominal, config.prediction_time);
  return estimator::PerturbationEstimator(config.estimator, law.k1(), law.k2());
}

}  // namespace

Compensator::Compensator(const CompensationConfig& config)
    : config_(config),
      model_(config.nominal.params),
      estimator_(makeEstimator(config)),
      fuzzy_(config.fuzzy) {}

void Compensator::reset() { estimator_.reset(); }

void Compensator::step(const plant::State& x, const Reference& r,
                       const Eigen::LLT<control::Mat4>& M_hat, double weight, double dt,
                       Compensation& out) {
  const Vec4 e = x.q - r.q;
  const Vec4 ed = x.qd - r.qd;
  // Step k's output uses delta_est,k; the update below produces delta_est,k+1.
  out.delta_est = estimator_.estimate();
  fuzzy_.compute(e, ed, out.delta_est, out.rho, out.u_fuzzy);
  out.total = out.delta_est + out.u_fuzzy;
  estimator_.update(e, ed, M_hat, weight, dt);
}

void Compensator::step(const plant::State& x, const Reference& r, double weight, double dt,
                       Compensation& out) {
  // Same call as MpcLaw::compute makes, so M^ (and its factor) is bitwise the one the
  // in-process controller would hand over.
  model_.evaluate(x.q, x.qd, config_.nominal.params.link_mass, ws_);
  step(x, r, ws_.llt, weight, dt, out);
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

void Controller::step(const plant::State& x, const Reference& r, double weight, double dt,
                      ControlOutput& out) {
  mpc_.compute(x, r, out.tau_mpc, mpc_ws_);
  compensator_.step(x, r, mpc_ws_.model.llt, weight, dt, out.compensation);
  out.tau = combine(out.tau_mpc, out.compensation, weight);
  out.weight = weight;
}

}  // namespace uvms::rmpf
