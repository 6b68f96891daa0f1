#include <uvms/control/estimator.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace uvms::estimator {

namespace {

void requirePositive(const Vec4& v, const char* name, bool allow_infinity) {
  for (int i = 0; i < 4; ++i) {
    const double x = v(i);
    const bool ok = !std::isnan(x) && x > 0.0 && (allow_infinity || std::isfinite(x));
    if (!ok) {
      throw std::invalid_argument(std::string("PerturbationEstimator: ") + name + "[" +
                                  std::to_string(i) + "] = " + std::to_string(x) +
                                  " must be " + (allow_infinity ? "> 0" : "finite and > 0"));
    }
  }
}

// alpha of eq. 35 for the closed MPC loop (eq. 34).
Mat8 makeAlpha(double k1, double k2) {
  if (!std::isfinite(k1) || !std::isfinite(k2)) {
    throw std::invalid_argument("PerturbationEstimator: K1 and K2 must be finite");
  }
  Mat8 a = Mat8::Zero();
  a.topRightCorner<4, 4>().setIdentity();
  a.bottomLeftCorner<4, 4>() = -k1 * Mat4::Identity();
  a.bottomRightCorner<4, 4>() = -k2 * Mat4::Identity();
  return a;
}

void requireHurwitz(const Mat8& alpha) {
  const Eigen::EigenSolver<Mat8> es(alpha, false);
  const double max_real = es.eigenvalues().real().maxCoeff();
  if (!(max_real < 0.0)) {
    throw std::invalid_argument(
        "PerturbationEstimator: alpha is not Hurwitz (max Re(eig) = " +
        std::to_string(max_real) + "); K1 and K2 must be > 0");
  }
}

// Solves alpha^T psi + psi alpha = -phi via vec(): (I (x) alpha^T + alpha^T (x) I) vec(psi)
// = -vec(phi). Start-up only, so the dynamic 64x64 system is fine.
Mat8 solveLyapunov(const Mat8& alpha, const Mat8& phi) {
  constexpr int n = 8;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n * n, n * n);
  const Mat8 at = alpha.transpose();
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      // column-major vec: index of psi(i, j) is i + n j.
      const int row = i + n * j;
      for (int k = 0; k < n; ++k) {
        A(row, k + n * j) += at(i, k);  // (alpha^T psi)(i, j) = sum_k at(i,k) psi(k,j)
        A(row, i + n * k) += alpha(k, j);  // (psi alpha)(i, j) = sum_k psi(i,k) alpha(k,j)
      }
    }
  }
  Eigen::VectorXd rhs(n * n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) rhs(i + n * j) = -phi(i, j);
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (!lu.isInvertible()) {
    throw std::invalid_argument("PerturbationEstimator: Lyapunov equation is singular");
  }
  const Eigen::VectorXd x = lu.solve(rhs);
  Mat8 psi;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) psi(i, j) = x(i + n * j);
  }
  return psi;
}

}  // namespace

PerturbationEstimator::PerturbationEstimator(const Config& config, double k1, double k2,
                                             const Mat4& M0)
    : config_(config), k1_(k1), k2_(k2), alpha_(makeAlpha(k1, k2)) {
  requirePositive(config_.phi_e, "phi_e", false);
  requirePositive(config_.phi_ed, "phi_ed", false);
  requirePositive(config_.gain, "gain", false);
  requirePositive(config_.limit, "limit", true);
  if (!M0.allFinite() || Eigen::LLT<Mat4>(M0).info() != Eigen::Success)
    throw std::invalid_argument("PerturbationEstimator: M0 must be symmetric positive definite");
  requireHurwitz(alpha_);

  phi_.setZero();
  phi_.diagonal() << config_.phi_e, config_.phi_ed;
  psi_ = solveLyapunov(alpha_, phi_);

  const double asym = (psi_ - psi_.transpose()).cwiseAbs().maxCoeff();
  if (!(asym <= 1e-9 * std::max(1.0, psi_.cwiseAbs().maxCoeff()))) {
    throw std::invalid_argument("PerturbationEstimator: psi is not symmetric (asymmetry " +
                                std::to_string(asym) + ")");
  }
  psi_ = 0.5 * (psi_ + psi_.transpose()).eval();
  const Eigen::LLT<Mat8> llt(psi_);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("PerturbationEstimator: psi is not positive definite");
  }
  // beta = [0; I], so beta^T psi is psi's lower block row.
  beta_t_psi_ = psi_.bottomRows<4>();
  xi_inverse_paper_ = M0 * config_.gain.asDiagonal() * M0;
  previous_llt_.compute(M0);
}

double PerturbationEstimator::lyapunovResidual() const {
  return (alpha_.transpose() * psi_ + psi_ * alpha_ + phi_).cwiseAbs().maxCoeff();
}

void PerturbationEstimator::reset() {
  state_.setZero();
  shadow_.setZero();
  z_.setZero();
  armed_ = false;
  frozen_ = false;
}

Vec4 PerturbationEstimator::estimate(const Mat4& M_hat) const {
  if (config_.form == Form::kPaper) return state_;
  return M_hat * state_;
}

void PerturbationEstimator::advanceShadow(const Eigen::LLT<Mat4>& M_llt, const Vec4& force,
                                          double dt) {
  // The nominal loop over one period with the command held, as the plant integrates it
  // (exact for e'' = const): e_c += dt ed_c + dt^2/2 a, ed_c += dt a, a = -K1 e_c - K2 ed_c
  // + M^-1 force.
  Vec4 a = M_llt.solve(force);
  a.noalias() -= k1_ * shadow_.head<4>();
  a.noalias() -= k2_ * shadow_.tail<4>();
  shadow_.head<4>() += dt * shadow_.tail<4>() + (0.5 * dt * dt) * a;
  shadow_.tail<4>() += dt * a;
}

const Vec8& PerturbationEstimator::observe(const Vec4& e, const Vec4& ed,
                                           const control::Actuation& previous) {
  z_ << e, ed;
  frozen_ = previous.held;
  if (frozen_) {
    // The plant's own law drove the last step: nothing of it is the controller's, so the
    // estimate stands still and the error after the hold starts a new free response.
    armed_ = false;
    return z_;
  }
  const bool shadowed = config_.shadow_error || config_.free_response;
  if (!armed_) {
    shadow_.setZero();
    if (config_.free_response) shadow_ << -e, -ed;
    armed_ = true;
  } else if (config_.shadow_error && !previous.withheld.isZero()) {
    // The previous step's saturation, known only now: it joins that step's shadow input.
    const Vec4 a = previous_llt_.solve(previous.withheld);
    shadow_.head<4>() += (0.5 * dt_previous_ * dt_previous_) * a;
    shadow_.tail<4>() += dt_previous_ * a;
  }
  if (shadowed) z_ += shadow_;
  return z_;
}

void PerturbationEstimator::integrate(const Mat4& M_hat, const Eigen::LLT<Mat4>& M_llt,
                                      const Vec4& unapplied, double dt) {
  if (frozen_) return;
  const Vec4 bz = beta_t_psi_ * z_;
  if (config_.shadow_error || config_.free_response)
    advanceShadow(M_llt, config_.shadow_error ? unapplied : Vec4::Zero(), dt);
  previous_llt_ = M_llt;
  dt_previous_ = dt;

  if (config_.form == Form::kAcceleration) {
    state_ += dt * config_.gain.cwiseProduct(bz);
    // Clamp in force units at this configuration, then back to acceleration.
    const Vec4 force = M_hat * state_;
    const Vec4 clamped = force.cwiseMax(-config_.limit).cwiseMin(config_.limit);
    if (clamped != force) state_ = M_llt.solve(clamped);
  } else {
    // Eq. 40: xi^-1 M^-T beta^T psi z (M^ symmetric, so M^-T = M^-1).
    state_ += dt * (xi_inverse_paper_ * M_llt.solve(bz));
    state_ = state_.cwiseMax(-config_.limit).cwiseMin(config_.limit);
  }
}

}  // namespace uvms::estimator
