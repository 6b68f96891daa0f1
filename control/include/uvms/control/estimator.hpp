#pragma once
/// @file Lyapunov-based perturbation estimator (paper eqs. 32-40).
#include <Eigen/Core>
#include <uvms/control/types.hpp>

namespace uvms::estimator {

using control::Mat4;
using control::Vec4;
using Mat8 = Eigen::Matrix<double, 8, 8>;
using Vec8 = Eigen::Matrix<double, 8, 1>;

struct Config {
  /// phi of eq. 36 = diag(phi_e, phi_ed), size 4 each, positive (dimensionless weights).
  Vec4 phi_e = Vec4::Ones();
  Vec4 phi_ed = Vec4::Ones();
  /// xi of eq. 37: 4x4 symmetric positive definite (the paper asks no more); smaller xi =
  /// faster estimate. [s^3 kg^-2] for the translational block (phi read as plain numbers);
  /// designXi() gives the documented default (docs/control.md, "Estimator gain design rule").
  Mat4 xi = 1e-3 * Mat4::Identity();
  /// |delta_est_i| <= limit_i [N, N, N m, N m]; a safety clamp against wind-up.
  Vec4 limit = Vec4::Constant(1e6);
  /// Integrate against the error the loop would show if the estimate were fully applied,
  /// so the estimate stays correct (no wind-up) while MPC runs alone (docs/control.md).
  bool shadow_error = true;
};

/// gamma [s^-3] of the default xi design rule (docs/control.md).
inline constexpr double kDefaultXiGamma = 50.0;

/// xi design rule: xi = (gamma M0^2)^-1, M0 = nominal M^(q = 0) with the nominal (constant)
/// link mass. Then xi^-1 M^-1 = gamma M0 at q = 0, so every axis' estimator loop is
/// s^3 + K2 s^2 + (K1 + gamma c) s + gamma b (b, c: entries of the axis' 2x2 psi), decoupled
/// despite the off-diagonal terms of M^. Throws std::invalid_argument unless gamma > 0.
Mat4 designXi(const control::NominalModel& nominal, double gamma = kDefaultXiGamma);
/// The diagonal approximation xi_ii = 1 / (gamma M0_ii^2): exact only when M0 is diagonal;
/// with the UVMS's pitch-link coupling it leaves slow coupled modes (docs/control.md).
Mat4 designXiDiagonal(const control::NominalModel& nominal, double gamma = kDefaultXiGamma);

/// delta_est' = xi^-1 M^-T beta^T psi e~ (eq. 40), psi from alpha^T psi + psi alpha = -phi
/// (eq. 36). Integrated with explicit Euler, one step per control period.
class PerturbationEstimator {
 public:
  /// k1, k2: the MPC gains (define alpha, eq. 35). Throws std::invalid_argument when
  /// the configuration is not positive or alpha is not Hurwitz.
  PerturbationEstimator(const Config& config, double k1, double k2);

  const Config& config() const { return config_; }
  const Mat8& alpha() const { return alpha_; }
  const Mat8& psi() const { return psi_; }
  /// max |alpha^T psi + psi alpha + phi| of the start-up solve.
  double lyapunovResidual() const;

  void reset(const Vec4& initial = Vec4::Zero());
  /// delta_est for the current step [N, N, N m, N m].
  const Vec4& estimate() const { return delta_est_; }

  /// One Euler step. e = q - q_d, ed = qd - qd_d (size 4); M_hat: factorised nominal M(q);
  /// weight in [0, 1]: the share of the estimate the loop applies this step; dt [s].
  /// Allocates nothing.
  void update(const Vec4& e, const Vec4& ed, const Eigen::LLT<Mat4>& M_hat, double weight,
              double dt);

 private:
  Config config_;
  Mat8 alpha_;
  Mat8 psi_;
  Mat8 phi_;
  Eigen::Matrix<double, 4, 8> beta_t_psi_;
  Mat4 xi_inverse_;
  Vec4 delta_est_ = Vec4::Zero();
  Vec8 shadow_ = Vec8::Zero();  ///< e~_c: error response to the unapplied share of the estimate
};

}  // namespace uvms::estimator
