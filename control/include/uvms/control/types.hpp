#pragma once
/// @file Types shared by the controller cores.
#include <uvms/plant/model.hpp>

namespace uvms::control {

using plant::Mat4;
using plant::Vec4;

/// Desired trajectory sample (paper eq. 22, Q_d = [q_d, qd_d, qdd_d]); size 4 each,
/// generalised coordinates [X m, Z m, pitch rad, link rad] and their derivatives.
struct Reference {
  Vec4 q = Vec4::Zero();
  Vec4 qd = Vec4::Zero();
  Vec4 qdd = Vec4::Zero();
};

/// What the plant did with the previous step's command: the feedback an estimator needs so
/// that it never integrates a difference the controller did not cause (saturation, hold).
struct Actuation {
  Vec4 applied = Vec4::Zero();   ///< generalised force the actuators applied [N, N, N m, N m]
  Vec4 withheld = Vec4::Zero();  ///< command minus applied (actuator limits); zero when held
  bool held = false;             ///< the plant's own hold law drove the step, not the command
};

/// What the controller believes about the plant: a parameter set (possibly wrong) and
/// which terms it models. The nominal link mass is constant (params.link_mass); the
/// amplitude/frequency of the true variation are ignored.
struct NominalModel {
  plant::Params params;
  bool drag = true;     ///< controller models D(qd) (scaled by params.drag)
  bool gravity = true;  ///< controller models h(q)
};

}  // namespace uvms::control
