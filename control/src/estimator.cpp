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

namespace {
Mat4 nominalMassAtZero(const control::NominalModel& nominal, double gamma) {
  if (!std::isfinite(gamma) || gamma <= 0.0) {
    throw std::invalid_argument("designXi: gamma must be finite and > 0");
  }
  const plant::Model model(nominal.params);
  Mat4 M;
  model.massMatrix(Vec4::Zero(), nominal.params.link_mass, M);
  return M;
}
}  // namespace

Mat4 designXi(const control::NominalModel& nominal, double gamma) {
  const Mat4 M = nominalMassAtZero(nominal, gamma);
  const Mat4 xi_inverse = gamma * M * M;
  Mat4 xi = xi_inverse.inverse();
  return 0.5 * (xi + xi.transpose());
}

Mat4 designXiDiagonal(const control::NominalModel& nominal, double gamma) {
  const Mat4 M = nominalMassAtZero(nominal, gamma);
  const Vec4 m = M.diagonal();
  return (gamma * m.array().square()).inverse().matrix().asDiagonal();
}

PerturbationEstimator::PerturbationEstimator(const Config& config, double k1, double k2)
    : config_(config), alpha_(makeAlpha(k1, k2)) {
  requirePositive(config_.phi_e, "phi_e", false);
  requirePositive(config_.phi_ed, "phi_ed", false);
  if (!config_.xi.allFinite() ||
      (config_.xi - config_.xi.transpose()).cwiseAbs().maxCoeff() >
          1e-12 * config_.xi.cwiseAbs().maxCoeff()) {
    throw std::invalid_argument("PerturbationEstimator: xi must be finite and symmetric");
  }
  const Eigen::LLT<Mat4> xi_llt(config_.xi);
  if (xi_llt.info() != Eigen::Success) {
    throw std::invalid_argument("PerturbationEstimator: xi must be positive definite");
  }
  xi_inverse_ = xi_llt.solve(Mat4::Identity());
  requirePositive(config_.limit, "limit", true);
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
}

double PerturbationEstimator::lyapunovResidual() const {
  return (alpha_.transpose() * psi_ + psi_ * alpha_ + phi_).cwiseAbs().maxCoeff();
}

void PerturbationEstimator::reset(const Vec4& initial) {
  delta_est_ = initial.cwiseMax(-config_.limit).cwiseMin(config_.limit);
  shadow_.setZero();
}

void PerturbationEstimator::update(const Vec4& e, const Vec4& ed, const Eigen::LLT<Mat4>& M_hat,
                                   double weight, double dt) {
  const double w = std::clamp(weight, 0.0, 1.0);
  Vec8 z;
  z << e, ed;
  if (config_.shadow_error) z += shadow_;

  // Eq. 40: xi^-1 M^-T beta^T psi z (M^ symmetric, so M^-T = M^-1).
  Vec4 rate = beta_t_psi_ * z;
  M_hat.solveInPlace(rate);
  rate = xi_inverse_ * rate;

  if (config_.shadow_error) {
    // e~_c' = alpha e~_c + beta M^-1 (-(1 - w) delta_est), with this step's estimate.
    Vec4 unapplied = -(1.0 - w) * delta_est_;
    M_hat.solveInPlace(unapplied);
    Vec8 shadow_rate;
    shadow_rate.noalias() = alpha_ * shadow_;
    shadow_rate.tail<4>() += unapplied;
    shadow_ += dt * shadow_rate;
  }
  delta_est_ += dt * rate;
  delta_est_ = delta_est_.cwiseMax(-config_.limit).cwiseMin(config_.limit);
}

}  // namespace uvms::estimator
