#include <uvms/control/mpc.hpp>

#include <cmath>
#include <stdexcept>

namespace uvms::mpc {

namespace {

double checkedPredictionTime(double td) {
  if (!std::isfinite(td) || td <= 0.0) {
    throw std::invalid_argument("MpcLaw: prediction_time t_d must be finite and > 0");
  }
  return td;
}

// Nominal terms of eq. 20 at x: fills ws.model (M^ factorised, C^ qd, h^, D^), zeroing the
// terms the controller does not model so the workspace holds exactly what the law used.
void evaluateNominal(const plant::Model& model, const NominalModel& nominal,
                     const plant::State& x, Workspace& ws) {
  model.evaluate(x.q, x.qd, nominal.params.link_mass, ws.model);
  if (!nominal.drag) ws.model.drag.setZero();
  if (!nominal.gravity) ws.model.gravity.setZero();
}

}  // namespace

MpcLaw::MpcLaw(const NominalModel& nominal, double prediction_time)
    : nominal_(nominal),
      model_(nominal.params),
      td_(checkedPredictionTime(prediction_time)),
      // R_3^-1 R_2 of eq. 28: (td^3/6)/(td^5/20) and (td^4/8)/(td^5/20), eqs. 30-31.
      k1_(10.0 / (3.0 * prediction_time * prediction_time)),
      k2_(5.0 / (2.0 * prediction_time)) {}

void MpcLaw::compute(const plant::State& x, const Reference& r, Vec4& tau,
                     Workspace& ws) const {
  evaluateNominal(model_, nominal_, x, ws);
  ws.e = x.q - r.q;
  ws.ed = x.qd - r.qd;
  const Vec4 qdd_cmd = r.qdd - k1_ * ws.e - k2_ * ws.ed;
  tau.noalias() = ws.model.M * qdd_cmd;
  tau += ws.model.coriolis + ws.model.gravity + ws.model.drag;
}

double MpcLaw::cost(const plant::State& x, const Reference& r, const Vec4& tau,
                    Workspace& ws) const {
  evaluateNominal(model_, nominal_, x, ws);
  ws.e = x.q - r.q;
  ws.ed = x.qd - r.qd;
  // Predicted acceleration error under the nominal dynamics (eq. 20).
  Vec4 a = tau - ws.model.coriolis - ws.model.gravity - ws.model.drag;
  ws.model.llt.solveInPlace(a);
  a -= r.qdd;
  // 1/2 (Q - Q_d)^T R (Q - Q_d) with the blocks of R below eq. 25 (each a multiple of I).
  const double td = td_;
  const double td2 = td * td;
  const double td3 = td2 * td;
  const double r11 = td, r12 = td2 / 2.0, r13 = td3 / 6.0;
  const double r22 = td3 / 3.0, r23 = td2 * td2 / 8.0, r33 = td3 * td2 / 20.0;
  const double quad = r11 * ws.e.squaredNorm() + 2.0 * r12 * ws.e.dot(ws.ed) +
                      2.0 * r13 * ws.e.dot(a) + r22 * ws.ed.squaredNorm() +
                      2.0 * r23 * ws.ed.dot(a) + r33 * a.squaredNorm();
  return 0.5 * quad;
}

}  // namespace uvms::mpc
