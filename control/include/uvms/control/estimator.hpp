#pragma once
/// @file Lyapunov-based perturbation estimator (paper eqs. 32-41), docs/control.md §2-4.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <uvms/control/types.hpp>

namespace uvms::estimator {

using control::Mat4;
using control::Vec4;
using Mat8 = Eigen::Matrix<double, 8, 8>;
using Vec8 = Eigen::Matrix<double, 8, 1>;

/// Which quantity eqs. 37-40 are written in.
enum class Form {
  /// The estimate is the perturbation's acceleration a^ = M^-1 delta_est, with a constant
  /// gain G = xi_a^-1: the loop of every axis is the same at every configuration, so a
  /// bandwidth means one thing (docs/control.md §4). delta_est = M^(q) a^.
  kAcceleration,
  /// Eq. 40 as printed: delta_est' = xi^-1 M^-1 beta^T psi e~ with the constant xi =
  /// M0^-1 G^-1 M0^-1 (M0 = M^ at q = 0): equal to kAcceleration at q = 0 only; its loop gain
  /// M^(q)^-1 xi^-1 M^(q)^-1 varies 500-fold along the paper's trajectory.
  kPaper,
};

struct Config {
  /// phi of eq. 36 = diag(phi_e, phi_ed), size 4 each, positive (dimensionless weights).
  Vec4 phi_e = Vec4::Ones();
  Vec4 phi_ed = Vec4::Ones();
  /// Per-axis loop gain g_i [s^-3] (G = diag(g)): a^_i' = g_i (b_i z_e + c_i z_ed).
  /// estimator_design.hpp derives it from a bandwidth.
  Vec4 gain = Vec4::Constant(50.0);
  Form form = Form::kAcceleration;
  /// |delta_est_i| <= limit_i [N, N, N m, N m]: a safety clamp, not part of the design.
  Vec4 limit = Vec4::Constant(1e6);
  /// The estimator integrates the error the loop would show if the full compensation were
  /// applied: what the plant did not get (blend weight < 1, actuator saturation) drives a
  /// shadow error instead of the estimate (docs/control.md §3).
  bool shadow_error = true;
  /// The error at the first step (and after a hold) is an initial condition, not a
  /// perturbation: the nominal loop's free response from it is subtracted (docs/control.md §3).
  bool free_response = true;
};

/// delta_est' per eq. 40 in the form of Config::form, psi from alpha^T psi + psi alpha = -phi
/// (eq. 36), one explicit Euler step per control period. State: the estimate and the shadow
/// error e~_c (e~ + e~_c is the error the estimate is driven by). Allocates nothing per step.
class PerturbationEstimator {
 public:
  /// k1, k2: the MPC gains (alpha, eq. 35); M0: nominal M^ at q = 0 (kPaper's xi). Throws
  /// std::invalid_argument when the configuration is not positive or alpha is not Hurwitz.
  PerturbationEstimator(const Config& config, double k1, double k2, const Mat4& M0);

  const Config& config() const { return config_; }
  const Mat8& alpha() const { return alpha_; }
  const Mat8& psi() const { return psi_; }
  /// max |alpha^T psi + psi alpha + phi| of the start-up solve.
  double lyapunovResidual() const;

  /// Back to zero estimate, unarmed: the next update takes its error as the initial one.
  void reset();
  /// delta_est [N, N, N m, N m] at the configuration whose nominal inertia is M_hat.
  Vec4 estimate(const Mat4& M_hat) const;
  /// The shadow error e~_c = [e_c; ed_c] (zero until armed).
  const Vec8& shadow() const { return shadow_; }

  /// One step in two halves. observe: e = q - q_d, ed = qd - qd_d and what the plant did with
  /// the previous step's command (its withheld part joins the shadow error; a held step
  /// freezes the estimate and disarms it, the next step arms it with its error). Returns the
  /// error the estimate is driven by, z = e~ + e~_c (size 8: e then ed).
  const Vec8& observe(const Vec4& e, const Vec4& ed, const control::Actuation& previous);
  /// integrate: advances the estimate by one Euler step on the observed z and the shadow
  /// error by one held-command step; M_hat and its factor at this state; unapplied: eq. 29's
  /// command tau_MPC - delta_est minus this step's command, as far as the controller knows it
  /// [N, ...] (-(1 - w) delta_est + w u_fuzzy). Does nothing after a held observation.
  void integrate(const Mat4& M_hat, const Eigen::LLT<Mat4>& M_llt, const Vec4& unapplied,
                 double dt);
  /// observe then integrate.
  void update(const Vec4& e, const Vec4& ed, const Mat4& M_hat, const Eigen::LLT<Mat4>& M_llt,
              const Vec4& unapplied, const control::Actuation& previous, double dt) {
    observe(e, ed, previous);
    integrate(M_hat, M_llt, unapplied, dt);
  }

 private:
  void advanceShadow(const Eigen::LLT<Mat4>& M_llt, const Vec4& force, double dt);

  Config config_;
  double k1_;
  double k2_;
  Mat8 alpha_;
  Mat8 psi_;
  Mat8 phi_;
  Eigen::Matrix<double, 4, 8> beta_t_psi_;
  Mat4 xi_inverse_paper_;  ///< kPaper: M0 G M0
  Vec4 state_ = Vec4::Zero();  ///< a^ (kAcceleration) or delta_est (kPaper)
  Vec8 shadow_ = Vec8::Zero();
  bool armed_ = false;
  bool frozen_ = false;  ///< the last observation was of a held step
  Vec8 z_ = Vec8::Zero();
  Eigen::LLT<Mat4> previous_llt_;  ///< M^ of the previous step, for its withheld force
  double dt_previous_ = 0.0;       ///< and its period
};

}  // namespace uvms::estimator
