// Plant-level checks: RK4 integration, energy, forced and gravity responses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "test_support.hpp"
#include "uvms/plant/model.hpp"

namespace uvms::plant {
namespace {

using test::kPi;
using test::Sampler;

PlantOptions conservative(bool gravity) {
  PlantOptions o;
  o.mass_variation = false;
  o.drag = false;
  o.gravity = gravity;
  return o;
}

// Integrates 20 s at 1 ms with no input and returns max |E(t) - E(0)| / |E(0)|.
double energyDrift(Plant& plant, State x) {
  const double dt = 1e-3;
  const double e0 = plant.energy(x, 0.0);
  double drift = 0.0;
  for (int k = 0; k < 20000; ++k) {
    plant.step(x, k * dt, dt, Vec4::Zero(), Vec4::Zero());
    drift = std::max(drift, std::abs(plant.energy(x, (k + 1) * dt) - e0) / std::abs(e0));
  }
  EXPECT_TRUE(x.q.allFinite());
  return drift;
}

TEST(PlantIntegration, EnergyConservedWithoutDragGravityAndInput) {
  Sampler rng(11);
  Plant plant(Params(), conservative(false));
  State x;
  x.q = rng.configuration();
  x.qd = rng.vector(1.0);
  const double drift = energyDrift(plant, x);
  std::cout << "relative energy drift, 20 s RK4 dt=1 ms, no gravity: " << drift << "\n";
  EXPECT_LT(drift, 1e-8);
}

TEST(PlantIntegration, EnergyConservedWithGravityAndBuoyancy) {
  // Gravity/buoyancy is conservative too: T + U must be conserved.
  Sampler rng(12);
  Plant plant(Params(), conservative(true));
  State x;
  x.q = rng.configuration();
  x.qd = rng.vector(1.0);
  const double drift = energyDrift(plant, x);
  std::cout << "relative energy drift, 20 s RK4 dt=1 ms, with gravity: " << drift << "\n";
  EXPECT_LT(drift, 1e-8);
}

TEST(PlantIntegration, DragDissipatesEnergy) {
  Sampler rng(13);
  PlantOptions o = conservative(false);
  o.drag = true;
  Plant plant(Params(), o);
  State x;
  x.q = rng.configuration();
  x.qd = rng.vector(1.0);
  const double e0 = plant.energy(x, 0.0);
  double prev = e0;
  for (int k = 0; k < 5000; ++k) {
    plant.step(x, k * 1e-3, 1e-3, Vec4::Zero(), Vec4::Zero());
    const double e = plant.energy(x, (k + 1) * 1e-3);
    ASSERT_LE(e, prev + 1e-12 * e0) << "step " << k;
    prev = e;
  }
  EXPECT_LT(prev, 0.9 * e0);
}

// Constant force F on X with the torques/forces that hold Z, pitch and link still:
// Xdd = F / m_X with m_X = m_v + E1 + m_l + E4 sin^2(alpha), all computed here from the
// parameters (column 0 of M as written in docs/model.md, not from the model code).
TEST(PlantIntegration, ConstantSurgeForceWithLinkHeldGivesTotalMassAcceleration) {
  const Params p;
  Plant plant(p, conservative(false));
  Sampler rng(14);
  const double F = 50.0;
  const double lv = p.vehicle_radius, hl = 0.5 * p.link_length, E4 = p.added_mass[kLink];
  for (int n = 0; n < 50; ++n) {
    State x;
    x.q = rng.configuration();
    const double ml = p.link_mass;
    const double th = x.q[kPitch], alpha = x.q[kPitch] + x.q[kLink];
    const double sa = std::sin(alpha), ca = std::cos(alpha);
    const double mX = p.vehicle_mass + p.added_mass[kX] + ml + E4 * sa * sa;
    const double xdd = F / mX;
    // Reaction the other axes must supply so that only X accelerates.
    Vec4 force;
    force << F, -E4 * sa * ca * xdd,
        (ml * (-lv * std::sin(th) - hl * sa) - E4 * sa * (lv * std::cos(x.q[kLink]) + hl)) * xdd,
        (-ml * hl * sa - E4 * hl * sa) * xdd;
    Vec4 qdd;
    plant.acceleration(x, 0.0, force, qdd);
    ASSERT_NEAR(qdd[kX], xdd, 1e-12);
    ASSERT_LE(qdd.tail<3>().cwiseAbs().maxCoeff(), 1e-12);
    // One 1 ms RK4 step from rest: Xd = F/m_X dt (Coriolis ~ Xd^2 is negligible here).
    plant.step(x, 0.0, 1e-3, force, Vec4::Zero());
    ASSERT_NEAR(x.qd[kX], xdd * 1e-3, 1e-9);
    ASSERT_LE(x.qd.tail<3>().cwiseAbs().maxCoeff(), 1e-9);
  }
  // At theta = phi = 0 X decouples from the other axes (sin alpha = 0): no holding
  // torques are needed and the link's transverse added mass does not act along X.
  State x;
  Vec4 qdd;
  plant.acceleration(x, 0.0, F * Vec4::Unit(kX), qdd);
  EXPECT_NEAR(qdd[kX], F / (p.vehicle_mass + p.added_mass[kX] + p.link_mass), 1e-12);
  EXPECT_LE(qdd.tail<3>().cwiseAbs().maxCoeff(), 1e-14);
}

TEST(PlantIntegration, RestWithZeroInputAcceleratesAsMinusMinvH) {
  const Params p;
  Plant plant(p);  // true plant: mass variation, drag and gravity on
  Sampler rng(15);
  for (int n = 0; n < 100; ++n) {
    State x;
    x.q = rng.configuration();
    const double t = rng.uniform(0.0, 20.0);
    Vec4 qdd;
    plant.acceleration(x, t, Vec4::Zero(), qdd);
    const double m = plant.linkMass(t);
    Mat4 M;
    plant.model().massMatrix(x.q, m, M);
    const Vec4 expected = -M.ldlt().solve(plant.model().gravityVector(x.q, m));
    ASSERT_LE((qdd - expected).cwiseAbs().maxCoeff(), 1e-10);
    // With neutral hull and a heavy link, the net gravity pulls Z down.
    ASSERT_LT((M * qdd)[kZ], 0.0);
  }
}

TEST(PlantIntegration, OptionsSwitchTermsAndMass) {
  const Params p;
  Plant full(p);
  PlantOptions off;
  off.mass_variation = false;
  off.drag = false;
  off.gravity = false;
  Plant bare(p, off);
  EXPECT_NEAR(full.linkMass(1.3), full.model().linkMass(1.3), 1e-15);
  EXPECT_DOUBLE_EQ(bare.linkMass(1.3), p.link_mass);

  Sampler rng(16);
  State x;
  x.q = rng.configuration();
  x.qd = rng.vector(1.0);
  const Vec4 force = rng.vector(20.0);
  const double t = 2.2;
  const double m = full.model().linkMass(t);
  Workspace ws;
  Vec4 qdd_model, qdd_full, qdd_bare;
  full.model().forwardDynamics(x.q, x.qd, m, force, qdd_model, ws);
  full.acceleration(x, t, force, qdd_full);
  EXPECT_LE((qdd_full - qdd_model).cwiseAbs().maxCoeff(), 1e-12);

  bare.acceleration(x, t, force, qdd_bare);
  full.model().evaluate(x.q, x.qd, p.link_mass, ws);
  const Vec4 expected = ws.llt.solve(force - ws.coriolis);
  EXPECT_LE((qdd_bare - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT((qdd_bare - qdd_full).cwiseAbs().maxCoeff(), 1e-3);
}

// With m_l(t) varying (no drag, no input) the equations carry no mdot terms, so the
// energy changes only by mdot (dT/dm_l + dU/dm_l) (docs/model.md section 7). A
// formulation with d/dt(M qd) including mdot would fail this. T and U are linear in m_l,
// so the central differences in m_l are exact; the work integral uses the trapezoid rule.
TEST(PlantIntegration, VaryingMassChangesEnergyOnlyByMassPower) {
  PlantOptions o;
  o.drag = false;
  Plant plant(Params(), o);
  const Model& model = plant.model();
  const Params& p = model.params();
  Sampler rng(18);
  State x;
  x.q = rng.configuration();
  x.qd = rng.vector(1.0);
  auto power = [&](const State& s, double t) {
    const double m = plant.linkMass(t);
    const double mdot = -p.link_mass_amplitude * p.link_mass_frequency *
                        std::sin(p.link_mass_frequency * t);
    const double dT = 0.5 * (model.kineticEnergy(s.q, s.qd, m + 1.0) -
                             model.kineticEnergy(s.q, s.qd, m - 1.0));
    const double dU = 0.5 * (model.potentialEnergy(s.q, m + 1.0) - model.potentialEnergy(s.q, m - 1.0));
    return mdot * (dT + dU);
  };
  const double dt = 1e-3;
  const double e0 = plant.energy(x, 0.0);
  double work = 0.0, max_abs_work = 0.0;
  for (int k = 0; k < 10000; ++k) {
    const double t = k * dt;
    const double p0 = power(x, t);
    plant.step(x, t, dt, Vec4::Zero(), Vec4::Zero());
    work += 0.5 * dt * (p0 + power(x, t + dt));
    max_abs_work = std::max(max_abs_work, std::abs(work));
  }
  const double de = plant.energy(x, 10000 * dt) - e0;
  std::cout << "energy change " << de << " J, mass-power work " << work << " J, mismatch "
            << de - work << " J\n";
  EXPECT_GT(max_abs_work, 1.0);  // the exchange is substantial, so the check is not vacuous
  EXPECT_NEAR(de, work, 1e-7 * (std::abs(e0) + max_abs_work));  // trapezoid error ~1e-9
}

// RK4 with time-varying mass and inputs must converge at 4th order: halving dt divides
// the error at t = 2 s by ~16 (reference: dt / 64).
TEST(PlantIntegration, Rk4ConvergesAtFourthOrderWithVaryingMass) {
  Sampler rng(17);
  State x0;
  x0.q = rng.configuration();
  x0.qd = rng.vector(1.0);
  const Vec4 tau = rng.vector(50.0);
  const Vec4 dist = rng.vector(10.0);
  auto run = [&](double dt) {
    Plant plant;  // default options: mass variation, drag, gravity on
    State x = x0;
    const int n = static_cast<int>(std::lround(2.0 / dt));
    for (int k = 0; k < n; ++k) plant.step(x, k * dt, dt, tau, dist);
    return x;
  };
  const State ref = run(0.05 / 64.0);
  auto err = [&](const State& x) {
    return std::max((x.q - ref.q).cwiseAbs().maxCoeff(), (x.qd - ref.qd).cwiseAbs().maxCoeff());
  };
  const double e1 = err(run(0.05)), e2 = err(run(0.025));
  const double ratio = e1 / e2;
  std::cout << "RK4 error dt=50 ms: " << e1 << ", dt=25 ms: " << e2 << ", ratio " << ratio << "\n";
  EXPECT_GT(ratio, 12.0);
  EXPECT_LT(ratio, 20.0);
}

}  // namespace
}  // namespace uvms::plant
