#pragma once
/// @file The plant service's own protection (pure: Eigen and the plant model only): every
/// command and disturbance is checked before it can reach the integrator, and in realtime
/// a command timeout hands the actuators to a local hold law (docs/reliability.md).
#include <cstdint>

#include <uvms/plant/model.hpp>
#include <uvms/sim/scenario.hpp>

namespace uvms::plant_service {

/// What the guard did with one input vector.
enum class InputVerdict {
  kAccepted,   ///< finite and within the limit: used unchanged
  kSaturated,  ///< finite, some element beyond the limit: clamped to +-limit
  kRejected,   ///< NaN or infinity somewhere: not used at all
};

/// Checks an input against per-axis limits; out is written only when not rejected.
InputVerdict guardInput(const plant::Vec4& in, const plant::Vec4& limit, plant::Vec4& out);

/// Counts of guardInput verdicts, for the stats file.
struct GuardCounters {
  std::uint64_t accepted = 0;
  std::uint64_t saturated = 0;
  std::uint64_t rejected = 0;
  void count(InputVerdict v) {
    (v == InputVerdict::kAccepted ? accepted : v == InputVerdict::kSaturated ? saturated
                                                                             : rejected) += 1;
  }
};

/// The fail-safe hold: tau = h0(q) + kp (q_hold - q) - kd qd, saturated to the actuator
/// limit. h0 is the gravity/buoyancy of the controller's nominal model (what the vehicle
/// itself knows), so the law needs nothing from the network.
class HoldLaw {
 public:
  HoldLaw(const control::NominalModel& nominal, const sim::SafetyConfig& safety);
  /// Starts holding at q_hold (called once when the timeout fires).
  void engage(const plant::Vec4& q_hold) { q_hold_ = q_hold; }
  const plant::Vec4& target() const { return q_hold_; }
  /// Command for state x (finite for finite x; saturated to the actuator limit).
  plant::Vec4 command(const plant::State& x) const;

 private:
  plant::Model model_;
  bool gravity_;
  double link_mass_;
  sim::SafetyConfig safety_;
  plant::Vec4 q_hold_ = plant::Vec4::Zero();
};

}  // namespace uvms::plant_service
