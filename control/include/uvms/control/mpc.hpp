#pragma once
/// @file Closed-form predictive control law (paper eqs. 18-31).
#include <uvms/control/types.hpp>

namespace uvms::mpc {

using control::Mat4;
using control::NominalModel;
using control::Reference;
using control::Vec4;

/// Scratch space of one MPC evaluation; after compute() it holds the nominal model's
/// terms at the current state, M_hat factorised, so the estimator can reuse them.
struct Workspace {
  plant::Workspace model;
  Vec4 e = Vec4::Zero();   ///< q - q_d
  Vec4 ed = Vec4::Zero();  ///< qd - qd_d
};

/// tau_MPC = M^(q)(qdd_d - K1 e - K2 ed) + C^(q,qd) qd + h^(q) + D^(qd), with
/// K1 = 10/(3 t_d^2), K2 = 5/(2 t_d): the minimiser of eq. 24 under the
/// second-order Taylor prediction of eq. 19 (see docs/control.md).
class MpcLaw {
 public:
  /// prediction_time: t_d [s] > 0 (the paper's "tau_r", Sec. V uses 1).
  MpcLaw(const NominalModel& nominal, double prediction_time);

  double predictionTime() const { return td_; }
  double k1() const { return k1_; }
  double k2() const { return k2_; }
  const plant::Model& model() const { return model_; }
  const NominalModel& nominal() const { return nominal_; }

  /// Nominal control (no perturbation estimate): writes tau [N, N, N m, N m].
  /// Allocates nothing.
  void compute(const plant::State& x, const Reference& r, Vec4& tau, Workspace& ws) const;

  /// The predicted cost CF of eq. 25 for a candidate tau, using the nominal model
  /// for the predicted acceleration (eq. 20). Used by tests; allocates nothing.
  double cost(const plant::State& x, const Reference& r, const Vec4& tau, Workspace& ws) const;

 private:
  NominalModel nominal_;
  plant::Model model_;
  double td_;
  double k1_;
  double k2_;
};

}  // namespace uvms::mpc
