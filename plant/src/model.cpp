// 4-DOF UVMS model: mass matrix from Jacobians, Coriolis from Christoffel symbols,
// gravity/buoyancy, quadratic drag, RK4 plant. Derivation in docs/model.md.
#include "uvms/plant/model.hpp"

#include <cmath>

namespace uvms::plant {

namespace {

// Trigonometry of one configuration, shared by M and its derivatives. Only two sincos
// calls: phi = alpha - theta follows from the angle-difference identities.
struct Trig {
  double s, c;      // sin/cos of pitch theta
  double sa, ca;    // sin/cos of absolute link angle alpha = theta + phi
  double sphi, cphi;  // sin/cos of the link joint angle phi
};

Trig trig(const Vec4& q) {
  Trig t{};
  t.s = std::sin(q[kPitch]);
  t.c = std::cos(q[kPitch]);
  const double alpha = q[kPitch] + q[kLink];
  t.sa = std::sin(alpha);
  t.ca = std::cos(alpha);
  t.cphi = t.ca * t.c + t.sa * t.s;
  t.sphi = t.sa * t.c - t.ca * t.s;
  return t;
}

// M is the Gram sum of weighted Jacobian rows (docs/model.md, "M via Jacobians"):
//   M = M0 + m_l (r1 r1^T + r2 r2^T) + E4 u u^T + w_b b b^T
// with r1 = [1, 0, A3, A4], r2 = [0, 1, B3, B4] the link-COM velocity rows (inertial X, Z),
// u = a + (l/2) b = [-sin a, cos a, l_v cos phi + l/2, l/2] the link added-mass row shifted
// to the link centre, b = [0, 0, 1, 1] the link's absolute angular rate and
// w_b = (m_l + E4) l^2/12 (rod inertia about its COM plus E4 (l^2/3 - l^2/4)).
// The entries below are those products written out, so the hot path touches each
// entry once; massMatrixAndDerivatives is checked against finite differences in the tests.
struct Rows {
  double A3, A4, B3, B4;  // link COM Jacobian entries [m]
  double u0, u1, u2, u3;  // added-mass row [-, -, m, m]
};

Rows rows(const Trig& t, double lv, double hl) {
  Rows r{};
  r.A4 = -hl * t.sa;
  r.B4 = hl * t.ca;
  r.A3 = -lv * t.s + r.A4;
  r.B3 = lv * t.c + r.B4;
  r.u0 = -t.sa;
  r.u1 = t.ca;
  r.u2 = lv * t.cphi + hl;
  r.u3 = hl;
  return r;
}

// Symmetric fill from the upper triangle.
void mirrorUpper(Mat4& A) {
  A(1, 0) = A(0, 1);
  A(2, 0) = A(0, 2);
  A(3, 0) = A(0, 3);
  A(2, 1) = A(1, 2);
  A(3, 1) = A(1, 3);
  A(3, 2) = A(2, 3);
}

void massFromRows(const Params& p, const Trig& t, const Rows& r, double ml, Mat4& M) {
  const double lv = p.vehicle_radius;
  const double hl = 0.5 * p.link_length;
  const double E4 = p.added_mass[kLink];
  const double wb = (ml + E4) * p.link_length * p.link_length / 12.0;
  M(0, 0) = p.vehicle_mass + p.added_mass[kX] + ml + E4 * r.u0 * r.u0;
  M(0, 1) = E4 * r.u0 * r.u1;
  M(0, 2) = ml * r.A3 + E4 * r.u0 * r.u2;
  M(0, 3) = ml * r.A4 + E4 * r.u0 * r.u3;
  M(1, 1) = p.vehicle_mass + p.added_mass[kZ] + ml + E4 * r.u1 * r.u1;
  M(1, 2) = ml * r.B3 + E4 * r.u1 * r.u2;
  M(1, 3) = ml * r.B4 + E4 * r.u1 * r.u3;
  // A3^2 + B3^2 = l_v^2 + h^2 + 2 l_v h cos phi, A3 A4 + B3 B4 = h^2 + l_v h cos phi.
  M(2, 2) = p.vehicle_inertia + p.added_mass[kPitch] + wb +
            ml * (lv * lv + hl * hl + 2.0 * lv * hl * t.cphi) + E4 * r.u2 * r.u2;
  M(2, 3) = wb + ml * (hl * hl + lv * hl * t.cphi) + E4 * r.u2 * r.u3;
  M(3, 3) = wb + ml * hl * hl + E4 * r.u3 * r.u3;
  mirrorUpper(M);
}

// dM/dpitch, dM/dlink from the row derivatives
//   d/dtheta: r1' = [0,0,-B3,-B4], r2' = [0,0,A3,A4], u' = [-u1, u0, 0, 0]
//   d/dphi:   r1' = [0,0,-B4,-B4], r2' = [0,0,A4,A4], u' = [-u1, u0, -l_v sin phi, 0].
void massDerivativesFromRows(const Params& p, const Trig& t, const Rows& r, double ml,
                             Mat4& dp, Mat4& dl) {
  const double lv = p.vehicle_radius;
  const double hl = 0.5 * p.link_length;
  const double E4 = p.added_mass[kLink];
  const double e00 = -2.0 * E4 * r.u0 * r.u1;
  const double e01 = E4 * (r.u0 * r.u0 - r.u1 * r.u1);
  const double ls = lv * t.sphi;

  dp(0, 0) = e00;
  dp(0, 1) = e01;
  dp(0, 2) = -ml * r.B3 - E4 * r.u1 * r.u2;
  dp(0, 3) = -ml * r.B4 - E4 * r.u1 * r.u3;
  dp(1, 1) = -e00;
  dp(1, 2) = ml * r.A3 + E4 * r.u0 * r.u2;
  dp(1, 3) = ml * r.A4 + E4 * r.u0 * r.u3;
  dp(2, 2) = 0.0;  // pitch only rotates the frame: the pitch/link block is invariant
  dp(2, 3) = 0.0;
  dp(3, 3) = 0.0;
  mirrorUpper(dp);

  dl(0, 0) = e00;
  dl(0, 1) = e01;
  dl(0, 2) = -ml * r.B4 - E4 * (r.u1 * r.u2 + r.u0 * ls);
  dl(0, 3) = -ml * r.B4 - E4 * r.u1 * r.u3;
  dl(1, 1) = -e00;
  dl(1, 2) = ml * r.A4 + E4 * (r.u0 * r.u2 - r.u1 * ls);
  dl(1, 3) = ml * r.A4 + E4 * r.u0 * r.u3;
  dl(2, 2) = -2.0 * ls * (ml * hl + E4 * r.u2);
  dl(2, 3) = -ls * (ml * hl + E4 * r.u3);
  dl(3, 3) = 0.0;
  mirrorUpper(dl);
}

// h = dU/dq from shared trigonometry.
Vec4 gravityFromTrig(const Params& p, const Trig& t, double ml) {
  const double wl = (ml - p.link_displaced_mass) * p.gravity;  // net link weight [N]
  const double wv = (p.vehicle_mass - p.vehicle_displaced_mass) * p.gravity;
  const double hl = 0.5 * p.link_length;
  Vec4 h;
  h << 0.0, wv + wl, wl * (p.vehicle_radius * t.c + hl * t.ca), wl * hl * t.ca;
  return h;
}

}  // namespace

Model::Model(const Params& params) : params_(params) {}

double Model::linkMass(double t) const {
  return params_.link_mass + params_.link_mass_amplitude * std::cos(params_.link_mass_frequency * t);
}

void Model::massMatrix(const Vec4& q, double link_mass, Mat4& M) const {
  const Trig t = trig(q);
  massFromRows(params_, t, rows(t, params_.vehicle_radius, 0.5 * params_.link_length), link_mass,
               M);
}

void Model::massMatrixAndDerivatives(const Vec4& q, double link_mass, Mat4& M, Mat4& dM_dpitch,
                                     Mat4& dM_dlink) const {
  const Trig t = trig(q);
  const Rows r = rows(t, params_.vehicle_radius, 0.5 * params_.link_length);
  massFromRows(params_, t, r, link_mass, M);
  massDerivativesFromRows(params_, t, r, link_mass, dM_dpitch, dM_dlink);
}

void Model::coriolisMatrix(const Vec4& q, const Vec4& qd, double link_mass, Mat4& C) const {
  Mat4 M, dM[2];
  massMatrixAndDerivatives(q, link_mass, M, dM[0], dM[1]);
  // C_ij = sum_k Gamma_ijk qd_k, Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i);
  // dM/dq_k is nonzero only for k = pitch, link.
  auto dMk = [&](int k, int i, int j) -> double {
    return (k == kPitch) ? dM[0](i, j) : (k == kLink) ? dM[1](i, j) : 0.0;
  };
  for (int i = 0; i < kDof; ++i) {
    for (int j = 0; j < kDof; ++j) {
      double cij = 0.0;
      for (int k = 0; k < kDof; ++k) {
        cij += 0.5 * (dMk(k, i, j) + dMk(j, i, k) - dMk(i, j, k)) * qd[k];
      }
      C(i, j) = cij;
    }
  }
}

Vec4 Model::gravityVector(const Vec4& q, double link_mass) const {
  return gravityFromTrig(params_, trig(q), link_mass);
}

Vec4 Model::dragVector(const Vec4& qd) const {
  return params_.drag.cwiseProduct(qd.cwiseAbs()).cwiseProduct(qd);
}

double Model::kineticEnergy(const Vec4& q, const Vec4& qd, double link_mass) const {
  // Deliberately independent of M: velocities of material points, and the link's
  // distributed inertia and added mass integrated along the rod (3-point Gauss-Legendre,
  // exact for the quadratic integrands). The tests compare M, C against this.
  const Params& p = params_;
  const double th = q[kPitch];
  const double alpha = q[kPitch] + q[kLink];
  const double alpha_d = qd[kPitch] + qd[kLink];
  const double l = p.link_length;
  const double lv = p.vehicle_radius;

  double T = 0.5 * (p.vehicle_mass + p.added_mass[kX]) * qd[kX] * qd[kX] +
             0.5 * (p.vehicle_mass + p.added_mass[kZ]) * qd[kZ] * qd[kZ] +
             0.5 * (p.vehicle_inertia + p.added_mass[kPitch]) * qd[kPitch] * qd[kPitch];

  // Mount point velocity (inertial X, Z) [m/s].
  const double vmx = qd[kX] - lv * std::sin(th) * qd[kPitch];
  const double vmz = qd[kZ] + lv * std::cos(th) * qd[kPitch];
  // Unit vectors along and normal to the link.
  const double ex = std::cos(alpha), ez = std::sin(alpha);
  const double nx = -ez, nz = ex;

  const double gx[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
  const double gw[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  double rigid = 0.0, added = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double s = 0.5 * l * (gx[k] + 1.0);  // map [-1, 1] -> [0, l]
    const double w = 0.5 * l * gw[k];
    // Velocity of the rod point at distance s: d/dt [p_m + s (cos a, sin a)].
    const double vx = vmx - s * ez * alpha_d;
    const double vz = vmz + s * ex * alpha_d;
    rigid += w * (vx * vx + vz * vz);
    const double vn = vx * nx + vz * nz;
    added += w * vn * vn;
  }
  T += 0.5 * (link_mass / l) * rigid + 0.5 * (p.added_mass[kLink] / l) * added;
  return T;
}

double Model::potentialEnergy(const Vec4& q, double link_mass) const {
  const Params& p = params_;
  const double zc = q[kZ] + p.vehicle_radius * std::sin(q[kPitch]) +
                    0.5 * p.link_length * std::sin(q[kPitch] + q[kLink]);
  return (p.vehicle_mass - p.vehicle_displaced_mass) * p.gravity * q[kZ] +
         (link_mass - p.link_displaced_mass) * p.gravity * zc;
}

namespace {

// Everything evaluate() fills except the factorisation.
void evaluateTerms(const Params& p, const Vec4& q, const Vec4& qd, double link_mass,
                   Workspace& ws) {
  const Trig t = trig(q);
  const Rows r = rows(t, p.vehicle_radius, 0.5 * p.link_length);
  massFromRows(p, t, r, link_mass, ws.M);
  massDerivativesFromRows(p, t, r, link_mass, ws.dM_dpitch, ws.dM_dlink);
  // C qd = Mdot qd - 1/2 [qd^T dM/dq_i qd]_i with Mdot = thd dM/dth + phid dM/dphi.
  const Vec4 a = ws.dM_dpitch * qd;
  const Vec4 b = ws.dM_dlink * qd;
  ws.coriolis.noalias() = qd[kPitch] * a + qd[kLink] * b;
  ws.coriolis[kPitch] -= 0.5 * qd.dot(a);
  ws.coriolis[kLink] -= 0.5 * qd.dot(b);
  ws.gravity = gravityFromTrig(p, t, link_mass);
  ws.drag = p.drag.cwiseProduct(qd.cwiseAbs()).cwiseProduct(qd);
}

// Solves M x = b for SPD M by a written-out 4x4 LDL^T (reads the lower triangle).
// Eigen's LLT goes through its generic blocked kernels, which cost several times more at
// this size, and LDL^T avoids the serial sqrt latencies; the plant calls this four times
// per RK4 step. No pivoting: M is SPD and well conditioned (docs/model.md).
Vec4 ldltSolve4(const Mat4& M, const Vec4& b) {
  const double d0 = M(0, 0), i0 = 1.0 / d0;
  const double l10 = M(1, 0) * i0, l20 = M(2, 0) * i0, l30 = M(3, 0) * i0;
  const double d1 = M(1, 1) - l10 * M(1, 0), i1 = 1.0 / d1;
  const double m21 = M(2, 1) - l20 * M(1, 0), m31 = M(3, 1) - l30 * M(1, 0);
  const double l21 = m21 * i1, l31 = m31 * i1;
  const double d2 = M(2, 2) - l20 * M(2, 0) - l21 * m21, i2 = 1.0 / d2;
  const double m32 = M(3, 2) - l30 * M(2, 0) - l31 * m21;
  const double l32 = m32 * i2;
  const double d3 = M(3, 3) - l30 * M(3, 0) - l31 * m31 - l32 * m32, i3 = 1.0 / d3;
  // L y = b (unit lower), then D L^T x = y.
  const double y0 = b[0];
  const double y1 = b[1] - l10 * y0;
  const double y2 = b[2] - l20 * y0 - l21 * y1;
  const double y3 = b[3] - l30 * y0 - l31 * y1 - l32 * y2;
  Vec4 x;
  x[3] = y3 * i3;
  x[2] = y2 * i2 - l32 * x[3];
  x[1] = y1 * i1 - l21 * x[2] - l31 * x[3];
  x[0] = y0 * i0 - l10 * x[1] - l20 * x[2] - l30 * x[3];
  return x;
}

}  // namespace

void Model::evaluate(const Vec4& q, const Vec4& qd, double link_mass, Workspace& ws) const {
  evaluateTerms(params_, q, qd, link_mass, ws);
  ws.llt.compute(ws.M);
}

void Model::forwardDynamics(const Vec4& q, const Vec4& qd, double link_mass, const Vec4& force,
                            Vec4& qdd, Workspace& ws) const {
  // ws.llt is filled for the caller (contract of evaluate); the solve itself uses the
  // written-out LDL^T, which is faster than Eigen's generic triangular solves at 4x4.
  evaluate(q, qd, link_mass, ws);
  qdd = ldltSolve4(ws.M, force - ws.coriolis - ws.drag - ws.gravity);
}

Plant::Plant(const Params& params, const PlantOptions& options)
    : model_(params), options_(options) {}

double Plant::linkMass(double t) const {
  return options_.mass_variation ? model_.linkMass(t) : model_.params().link_mass;
}

namespace {

// qdd for a known link mass; the options select which terms the true plant includes.
void plantAcceleration(const Model& model, const PlantOptions& o, const Vec4& q, const Vec4& qd,
                       double link_mass, const Vec4& force, Workspace& ws, Vec4& qdd) {
  // ws.llt is not needed here (the plant's workspace is private), so skip Eigen's LLT.
  evaluateTerms(model.params(), q, qd, link_mass, ws);
  Vec4 rhs = force - ws.coriolis;
  if (o.drag) rhs -= ws.drag;
  if (o.gravity) rhs -= ws.gravity;
  qdd = ldltSolve4(ws.M, rhs);
}

}  // namespace

void Plant::acceleration(const State& state, double t, const Vec4& force, Vec4& qdd) {
  plantAcceleration(model_, options_, state.q, state.qd, linkMass(t), force, ws_, qdd);
}

void Plant::step(State& state, double t, double dt, const Vec4& tau, const Vec4& disturbance) {
  // Classic RK4 on (q, qd); the input is a zero-order hold over the step. Stages 2 and 3
  // share the mid-step time, so m_l(t) is evaluated three times.
  const Vec4 force = tau + disturbance;
  const double half = 0.5 * dt;
  const double m0 = linkMass(t), m_half = linkMass(t + half), m1 = linkMass(t + dt);
  Vec4 k1v, k2v, k3v, k4v;  // stage accelerations
  Vec4 q, qd2, qd3, qd4;    // stage configurations and velocities
  plantAcceleration(model_, options_, state.q, state.qd, m0, force, ws_, k1v);

  q = state.q + half * state.qd;
  qd2 = state.qd + half * k1v;
  plantAcceleration(model_, options_, q, qd2, m_half, force, ws_, k2v);

  q = state.q + half * qd2;
  qd3 = state.qd + half * k2v;
  plantAcceleration(model_, options_, q, qd3, m_half, force, ws_, k3v);

  q = state.q + dt * qd3;
  qd4 = state.qd + dt * k3v;
  plantAcceleration(model_, options_, q, qd4, m1, force, ws_, k4v);

  const double w = dt / 6.0;
  state.q += w * (state.qd + 2.0 * (qd2 + qd3) + qd4);
  state.qd += w * (k1v + 2.0 * (k2v + k3v) + k4v);
}

double Plant::energy(const State& state, double t) const {
  const double m = linkMass(t);
  double e = model_.kineticEnergy(state.q, state.qd, m);
  if (options_.gravity) e += model_.potentialEnergy(state.q, m);
  return e;
}

}  // namespace uvms::plant
