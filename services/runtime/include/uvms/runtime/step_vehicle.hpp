#pragma once
/// @file A vehicle of a step consumer (fuzzy, mpc, the lockstep plant): it declares the
/// inputs step k needs in its constructor (join().need(...)) and implements runStep(k);
/// the joining, waiting, staleness, diagnostics and counters are the Join's.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include <uvms/runtime/join.hpp>
#include <uvms/runtime/process.hpp>

namespace uvms::runtime {

class StepVehicle : public Vehicle {
 public:
  StepVehicle(Process& process, std::size_t index)
      : Vehicle(process, index), join_(process.clock(), process.steps(), process.stepPeriodNs()) {
    telemetry_.latency = &join_.latency();
  }

  void onWake(std::int64_t now) override { advance(now); }
  bool awaitingFinalState() const override { return join_.lastStepDone() && !done(); }
  void plantGone() override {
    final_state_missing_ = true;
    markDone();
  }
  std::string waitingFor() const override {
    const std::string lacks = join_.waitingFor();
    if (lacks.empty()) return lacks;
    return "step " + std::to_string(join_.next()) + ": still waiting for " + lacks + " (newest: " +
           join_.newestSteps() + ")";
  }
  /// completed, final_state_missing, steps, next_step, and the join's account of its inputs.
  void stats(nlohmann::json& j) const override {
    j["completed"] = completed_ || final_state_missing_;
    j["final_state_missing"] = final_state_missing_;
    j["join"] = join_.json();
    j["steps"] = join_.steps();
    j["next_step"] = join_.next();
  }

 protected:
  Join& join() { return join_; }
  const Join& join() const { return join_; }
  /// Runs every step that is due; asks for a wake when the clock waits with a deadline.
  void advance(std::int64_t now) {
    const std::uint64_t before = join_.steps();
    const std::int64_t wake = join_.advance(now, blocked(), [this](std::uint64_t k) { runStep(k); });
    if (join_.steps() != before) {
      telemetry_.step = join_.next() - 1;
      telemetry_.steps = join_.steps();
      progressed();
    }
    if (wake > 0) wakeAt(wake);
  }
  /// The step function: every needed input's used() is set for k.
  virtual void runStep(std::uint64_t k) = 0;
  /// The run ended normally (the final state arrived).
  void endRun() {
    completed_ = true;
    markDone();
  }

 private:
  Join join_;
  bool completed_ = false;
  bool final_state_missing_ = false;
};

}  // namespace uvms::runtime
