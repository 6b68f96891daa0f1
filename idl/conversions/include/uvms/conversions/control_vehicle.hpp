#pragma once
/// @file What the vehicles of the two control services (fuzzy, mpc) share: step k needs
/// PlantState(k), Reference(k) (in real time the newest stands in for a missing one) and a
/// SupervisorStatus promising k; the state starts the step in real time; PlantState(N) ends
/// the run. A service adds its own inputs after these (their `needed` may ask the status).
#include <algorithm>

#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/status.hpp>
#include <uvms/runtime/step_vehicle.hpp>

namespace uvms::conversions {

class ControlVehicle : public runtime::StepVehicle {
 public:
  /// limits: the scenario's physical ranges (limitsOf).
  ControlVehicle(runtime::Process& p, std::size_t index, const Limits& limits)
      : StepVehicle(p, index), state_("PlantState"), reference_("Reference"), status_("SupervisorStatus") {
    state_.rules = rules<::uvms::PlantState>(limits);
    reference_.rules = rules<::uvms::Reference>(limits);
    status_.rules = rules<::uvms::SupervisorStatus>(limits);
    // A status speaks for every step it promises: its horizon and its ramp lie in the window
    // (a horizon or a switch past the final step N promises nothing more than N).
    status_.furthest_step = [n = p.steps()](const ::uvms::SupervisorStatus& s) {
      return std::max({s.step(), std::min<std::uint64_t>(s.valid_through_step(), n),
                       std::min<std::uint64_t>(s.switch_step(), n)});
    };
    p.port<::uvms::PlantState>(runtime::kPlantStateTopic).attach(*this, state_);
    p.port<::uvms::Reference>(runtime::kReferenceTopic).attach(*this, reference_);
    p.port<::uvms::SupervisorStatus>(runtime::kSupervisorStatusTopic).attach(*this, status_);
    join().need(state_);
    join().need(reference_);
    join().need(status_);
    join().trigger(state_);
    // Written ahead of the clock from step 0 and integrated from there (the compensator's
    // estimate): lockstep subscribes to PlantState only once Reference(0) is here.
    needAtStart(reference_);
  }

  /// The ports these inputs arrive on (the service's open()).
  static void openPorts(runtime::Process& p) {
    p.port<::uvms::PlantState>(runtime::kPlantStateTopic);
    p.port<::uvms::Reference>(runtime::kReferenceTopic);
    p.port<::uvms::SupervisorStatus>(runtime::kSupervisorStatusTopic);
  }

  void onSample(runtime::InputBase& input, std::int64_t now) override {
    if (&input == &state_ && state_.last().step() >= process().steps()) {
      endRun();  // PlantState(N): the end of the run
      return;
    }
    advance(now);
  }

  void stats(nlohmann::json& j) const override {
    StepVehicle::stats(j);
    j["skipped_states"] = join().superseded();
    j["stale_references"] = join().uses(reference_).older;
    j["rejected_references"] = reference_.rejected().total();
    j["missed_status_ramps"] = status_.fold.missedRamps();
    j["statuses"] = status_.fold.absorbed();
  }

 protected:
  /// The status's ramp in force at k (weight, mode, start of the ramp).
  const StatusTracker& status() const { return status_.fold; }
  /// After step k: the ramps before k are no longer needed.
  void stepped(std::uint64_t k) { status_.fold.prune(k); }

  runtime::StepInput<::uvms::PlantState> state_;
  runtime::StepInput<::uvms::Reference> reference_;
  runtime::FoldInput<::uvms::SupervisorStatus, StatusTracker> status_;
};

}  // namespace uvms::conversions
