#pragma once
/// @file
/// 4-DOF UVMS model (paper Sec. "Underwater manipulator dynamics", reduced to the
/// simulation section's q = [X, Z, pitch, link]). Pure Eigen; see docs/model.md for
/// the derivation, frames, sign conventions and the source of every parameter.

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace uvms::plant {

inline constexpr int kDof = 4;
/// Generalised coordinates/velocities/forces, order [X, Z, pitch, link].
using Vec4 = Eigen::Matrix<double, kDof, 1>;
using Mat4 = Eigen::Matrix<double, kDof, kDof>;

enum Axis : int { kX = 0, kZ = 1, kPitch = 2, kLink = 3 };
inline constexpr const char* kAxisNames[kDof] = {"x", "z", "pitch", "link"};

/// Physical parameters. Defaults are the paper's Table 3 plus the documented
/// choices of docs/model.md ("our choice" rows).
struct Params {
  double vehicle_mass = 100.0;            ///< m_v [kg], Table 3
  double vehicle_radius = 1.0;            ///< l_v [m], Table 3; also the link mount offset
  double vehicle_inertia = 40.0;          ///< I_v about body y [kg m^2]; our choice 2/5 m_v l_v^2
  double vehicle_displaced_mass = 100.0;  ///< rho*V_v [kg]; our choice: neutrally buoyant hull
  double link_mass = 20.0;                ///< m0 [kg], Table 3
  double link_mass_amplitude = 10.0;      ///< A in m_l(t) = m0 + A cos(w t) [kg], Sec. V
  double link_mass_frequency = 0.5;       ///< w [rad/s], Sec. V
  double link_length = 1.0;               ///< l_l [m], Table 3
  double link_displaced_mass = 10.0;      ///< rho*V_l [kg]; our choice
  /// Added-mass coefficients E (Table 3), size 4, generalised coordinates:
  /// [X kg, Z kg, pitch kg m^2 (vehicle), link transverse added mass kg].
  Vec4 added_mass = (Vec4() << 2.0, 2.0, 1.0, 1.0).finished();
  /// Quadratic drag coefficients F (Table 3), size 4, generalised coordinates:
  /// D_i = F_i |qd_i| qd_i; units [kg/m, kg/m, kg m^2, kg m^2].
  Vec4 drag = (Vec4() << 5.0, 5.0, 1.0, 1.0).finished();
  double gravity = 9.81;  ///< g [m/s^2], acts along -Z (Z points up)
};

/// Position and velocity of the 4 generalised coordinates.
struct State {
  Vec4 q = Vec4::Zero();   ///< [X m, Z m, pitch rad, link rad] (inertial X-Z plane)
  Vec4 qd = Vec4::Zero();  ///< time derivative of q
};

/// Scratch space for one model evaluation. Preallocated, fixed size: using it allocates nothing.
struct Workspace {
  Mat4 M = Mat4::Zero();
  Mat4 dM_dpitch = Mat4::Zero();
  Mat4 dM_dlink = Mat4::Zero();
  Vec4 coriolis = Vec4::Zero();  ///< C(q, qd) qd
  Vec4 gravity = Vec4::Zero();   ///< h(q)
  Vec4 drag = Vec4::Zero();      ///< D(qd)
  Eigen::LLT<Mat4> llt;
};

/// Constant model: parameters plus derived constants. Every evaluation takes the link
/// mass explicitly so the same model serves the true plant (m_l(t)) and a controller's
/// nominal belief (constant m0). Thread-safe: all mutable data lives in Workspace.
class Model {
 public:
  explicit Model(const Params& params = Params());

  const Params& params() const { return params_; }

  /// Link mass m_l(t) = m0 + A cos(w t) [kg] (paper Sec. V).
  double linkMass(double t) const;

  /// M(q) [4x4], symmetric positive definite (paper eq. 8 incl. added mass, eqs. 1-5).
  void massMatrix(const Vec4& q, double link_mass, Mat4& M) const;
  /// M(q) and its partial derivatives with respect to pitch and link angle
  /// (M depends on nothing else).
  void massMatrixAndDerivatives(const Vec4& q, double link_mass, Mat4& M, Mat4& dM_dpitch,
                                Mat4& dM_dlink) const;
  /// Full Coriolis/centripetal matrix C(q, qd) from the Christoffel symbols of M
  /// (so Mdot - 2C is skew-symmetric).
  void coriolisMatrix(const Vec4& q, const Vec4& qd, double link_mass, Mat4& C) const;
  /// h(q) = dU/dq: gravity minus buoyancy (paper eqs. 12-16) [N, N, N m, N m].
  Vec4 gravityVector(const Vec4& q, double link_mass) const;
  /// D(qd): quadratic drag (paper eqs. 9-11 in Table 3's coefficients).
  Vec4 dragVector(const Vec4& qd) const;

  /// Kinetic energy T(q, qd) incl. added mass [J] (paper eqs. 1-4).
  double kineticEnergy(const Vec4& q, const Vec4& qd, double link_mass) const;
  /// Potential energy U(q) of gravity and buoyancy [J], zero at Z = 0 and horizontal link.
  double potentialEnergy(const Vec4& q, double link_mass) const;

  /// Fills ws with M, dM/dpitch, dM/dlink, C qd, h and D at (q, qd) and factorises M.
  void evaluate(const Vec4& q, const Vec4& qd, double link_mass, Workspace& ws) const;

  /// Forward dynamics (paper eq. 17): qdd = M^-1 (force - C qd - D - h), where force is the
  /// total generalised force applied (actuator command plus external disturbance).
  void forwardDynamics(const Vec4& q, const Vec4& qd, double link_mass, const Vec4& force,
                       Vec4& qdd, Workspace& ws) const;

 private:
  Params params_;
};

/// Options for the true plant's integration.
struct PlantOptions {
  bool mass_variation = true;  ///< m_l(t) varies (true plant) or stays m0
  bool drag = true;            ///< include D(qd)
  bool gravity = true;         ///< include h(q)
};

/// The true plant: Model + RK4 integrator + preallocated workspace. Inputs (actuator
/// command and disturbance) are held constant over a step, as in the sampled-data
/// distributed system; m_l(t) is evaluated at each RK4 stage time.
class Plant {
 public:
  explicit Plant(const Params& params = Params(), const PlantOptions& options = PlantOptions());

  const Model& model() const { return model_; }
  const PlantOptions& options() const { return options_; }

  /// Advances state from t to t + dt with RK4. tau and disturbance: generalised forces,
  /// size 4, [N, N, N m, N m]. Allocates nothing.
  void step(State& state, double t, double dt, const Vec4& tau, const Vec4& disturbance);

  /// qdd at (t, state) for a total generalised force (used by step and by tests).
  void acceleration(const State& state, double t, const Vec4& force, Vec4& qdd);

  /// Link mass the plant uses at time t [kg].
  double linkMass(double t) const;

  /// Total mechanical energy T + U at time t [J] (gravity term only when enabled).
  double energy(const State& state, double t) const;

 private:
  Model model_;
  PlantOptions options_;
  Workspace ws_;
};

}  // namespace uvms::plant
