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

// Rows of the weighted Jacobians whose Gram sum is M (docs/model.md, "M via Jacobians"):
//   M = M0 + m_l (r1 r1^T + r2 r2^T) + E4 u u^T + w_b b b^T
// r1, r2: link COM velocity rows (inertial X, Z); u = a + (l/2) b: link added-mass row
// shifted to the link centre; b = [0,0,1,1]: link absolute angular rate.
struct Rows {
  Vec4 r1, r2, u;
};

Rows rows(const Trig& t, double lv, double hl) {
  Rows r;
  r.r1 << 1.0, 0.0, -lv * t.s - hl * t.sa, -hl * t.sa;
  r.r2 << 0.0, 1.0, lv * t.c + hl * t.ca, hl * t.ca;
  r.u << -t.sa, t.ca, lv * t.cphi + hl, hl;
  return r;
}

}  // namespace

Model::Model(const Params& params) : params_(params) {}

double Model::linkMass(double t) const {
  return params_.link_mass + params_.link_mass_amplitude * std::cos(params_.link_mass_frequency * t);
}

namespace {

// M from precomputed rows, shared by massMatrix and massMatrixAndDerivatives.
void massFromRows(const Params& p, const Rows& r, double link_mass, Mat4& M) {
  const double l2 = p.link_length * p.link_length;
  // Link rotational inertia about its COM plus the part of the strip-theory added
  // mass not captured by u u^T: E4 (l^2/3 - l^2/4) = E4 l^2/12.
  const double wb = (link_mass + p.added_mass[kLink]) * l2 / 12.0;

  M.noalias() = link_mass * (r.r1 * r.r1.transpose() + r.r2 * r.r2.transpose());
  M.noalias() += p.added_mass[kLink] * (r.u * r.u.transpose());
  M(kX, kX) += p.vehicle_mass + p.added_mass[kX];
  M(kZ, kZ) += p.vehicle_mass + p.added_mass[kZ];
  M(kPitch, kPitch) += p.vehicle_inertia + p.added_mass[kPitch] + wb;
  M(kPitch, kLink) += wb;
  M(kLink, kPitch) += wb;
  M(kLink, kLink) += wb;
}

}  // namespace

void Model::massMatrix(const Vec4& q, double link_mass, Mat4& M) const {
  massFromRows(params_, rows(trig(q), params_.vehicle_radius, 0.5 * params_.link_length),
               link_mass, M);
}

void Model::massMatrixAndDerivatives(const Vec4& q, double link_mass, Mat4& M, Mat4& dM_dpitch,
                                     Mat4& dM_dlink) const {
  const Params& p = params_;
  const double lv = p.vehicle_radius;
  const double hl = 0.5 * p.link_length;
  const double E4 = p.added_mass[kLink];
  const Trig t = trig(q);
  const Rows r = rows(t, lv, hl);
  massFromRows(p, r, link_mass, M);

  // Partial derivatives of the rows (only columns pitch/link of r1, r2 depend on q).
  Vec4 r1_p, r2_p, u_p, r1_l, r2_l, u_l;
  r1_p << 0.0, 0.0, -r.r2[kPitch], -r.r2[kLink];
  r2_p << 0.0, 0.0, r.r1[kPitch], r.r1[kLink];
  u_p << -t.ca, -t.sa, 0.0, 0.0;
  r1_l << 0.0, 0.0, -hl * t.ca, -hl * t.ca;
  r2_l << 0.0, 0.0, -hl * t.sa, -hl * t.sa;
  u_l << -t.ca, -t.sa, -lv * t.sphi, 0.0;

  // d(v v^T) = dv v^T + v dv^T; build the asymmetric half then symmetrise.
  Mat4 half;
  half.noalias() = link_mass * (r1_p * r.r1.transpose() + r2_p * r.r2.transpose());
  half.noalias() += E4 * (u_p * r.u.transpose());
  dM_dpitch = half + half.transpose();
  half.noalias() = link_mass * (r1_l * r.r1.transpose() + r2_l * r.r2.transpose());
  half.noalias() += E4 * (u_l * r.u.transpose());
  dM_dlink = half + half.transpose();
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
  const Params& p = params_;
  const double wl = (link_mass - p.link_displaced_mass) * p.gravity;  // net link weight [N]
  const double wv = (p.vehicle_mass - p.vehicle_displaced_mass) * p.gravity;
  const double hl = 0.5 * p.link_length;
  const double c = std::cos(q[kPitch]);
  const double ca = std::cos(q[kPitch] + q[kLink]);
  Vec4 h;
  h << 0.0, wv + wl, wl * (p.vehicle_radius * c + hl * ca), wl * hl * ca;
  return h;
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

void Model::evaluate(const Vec4& q, const Vec4& qd, double link_mass, Workspace& ws) const {
  massMatrixAndDerivatives(q, link_mass, ws.M, ws.dM_dpitch, ws.dM_dlink);
  // C qd = Mdot qd - 1/2 [qd^T dM/dq_i qd]_i with Mdot = thd dM/dth + phid dM/dphi.
  const Vec4 a = ws.dM_dpitch * qd;
  const Vec4 b = ws.dM_dlink * qd;
  ws.coriolis.noalias() = qd[kPitch] * a + qd[kLink] * b;
  ws.coriolis[kPitch] -= 0.5 * qd.dot(a);
  ws.coriolis[kLink] -= 0.5 * qd.dot(b);
  ws.gravity = gravityVector(q, link_mass);
  ws.drag = dragVector(qd);
  ws.llt.compute(ws.M);
}

void Model::forwardDynamics(const Vec4& q, const Vec4& qd, double link_mass, const Vec4& force,
                            Vec4& qdd, Workspace& ws) const {
  evaluate(q, qd, link_mass, ws);
  qdd = ws.llt.solve(force - ws.coriolis - ws.drag - ws.gravity);
}

Plant::Plant(const Params& params, const PlantOptions& options)
    : model_(params), options_(options) {}

double Plant::linkMass(double t) const {
  return options_.mass_variation ? model_.linkMass(t) : model_.params().link_mass;
}

void Plant::acceleration(const State& state, double t, const Vec4& force, Vec4& qdd) {
  model_.evaluate(state.q, state.qd, linkMass(t), ws_);
  Vec4 rhs = force - ws_.coriolis;
  if (options_.drag) rhs -= ws_.drag;
  if (options_.gravity) rhs -= ws_.gravity;
  qdd = ws_.llt.solve(rhs);
}

void Plant::step(State& state, double t, double dt, const Vec4& tau, const Vec4& disturbance) {
  // Classic RK4 on (q, qd); the input is a zero-order hold over the step.
  const Vec4 force = tau + disturbance;
  const double half = 0.5 * dt;
  State s;
  Vec4 k1v, k2v, k3v, k4v;  // accelerations at the four stages
  acceleration(state, t, force, k1v);
  const Vec4 k1q = state.qd;

  s.q = state.q + half * k1q;
  s.qd = state.qd + half * k1v;
  acceleration(s, t + half, force, k2v);
  const Vec4 k2q = s.qd;

  s.q = state.q + half * k2q;
  s.qd = state.qd + half * k2v;
  acceleration(s, t + half, force, k3v);
  const Vec4 k3q = s.qd;

  s.q = state.q + dt * k3q;
  s.qd = state.qd + dt * k3v;
  acceleration(s, t + dt, force, k4v);
  const Vec4 k4q = s.qd;

  const double w = dt / 6.0;
  state.q += w * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
  state.qd += w * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
}

double Plant::energy(const State& state, double t) const {
  const double m = linkMass(t);
  double e = model_.kineticEnergy(state.q, state.qd, m);
  if (options_.gravity) e += model_.potentialEnergy(state.q, m);
  return e;
}

}  // namespace uvms::plant
