#pragma once
/// @file uvms-mpc: MpcLaw + rmpf::combine -> ActuatorCommand (lockstep or realtime).
#include <chrono>
#include <cstdint>
#include <memory>

#include <uvms/control/mpc.hpp>
#include <uvms/control/rmpf.hpp>
#include <uvms/dds/run_end.hpp>
#include <uvms/svc/kit.hpp>

namespace uvms::mpcsvc {

struct MpcOptions {
  double comp_wait_us = 200.0;  ///< realtime: wait this long for Compensation(k) [us]
  /// Realtime: an older compensation is used only while it is at most this old [ms]; past
  /// it the command is plain MPC (w = 0) until the compensator returns.
  double comp_max_age_ms = 20.0;
};

class MpcService final : public svc::Service {
 public:
  explicit MpcService(const MpcOptions& options) : opts_(options) {}
  void configure(svc::Context& ctx) override;
  void open(svc::Context& ctx) override;
  int run(svc::Context& ctx) override;
  void finish(svc::Context& ctx) override;

 private:
  int runLockstep(svc::Context& ctx);
  int runRealtime(svc::Context& ctx);
  /// True (and logged) once every step is commanded and the plant left without PlantState(N).
  bool plantLeftAfterLastStep(std::uint64_t n);
  /// Drains every reader into the rings / tracker (ours only). Returns states seen.
  void drain(svc::Context& ctx);
  /// Computes and publishes the command of step k. comp may be null when w == 0.
  void computeAndPublish(svc::Context& ctx, const ::uvms::PlantState& s,
                         const ::uvms::Reference& ref, const rmpf::Compensation& comp, double w,
                         ::uvms::Mode mode, std::uint64_t hold_start);

  MpcOptions opts_;
  std::unique_ptr<mpc::MpcLaw> law_;
  mpc::Workspace ws_;
  std::unique_ptr<dds::Reader<::uvms::PlantState>> state_;
  std::unique_ptr<dds::Reader<::uvms::Reference>> ref_;
  std::unique_ptr<dds::Reader<::uvms::Compensation>> comp_;
  std::unique_ptr<dds::Reader<::uvms::SupervisorStatus>> status_;
  std::unique_ptr<dds::Writer<::uvms::ActuatorCommand>> cmd_;

  svc::StepRing<::uvms::PlantState, 256> states_;
  svc::StepRing<::uvms::Reference, 512> refs_;
  svc::StepRing<::uvms::Compensation, 256> comps_;
  svc::StatusTracker tracker_;
  svc::HoldReference hold_;
  control::Reference held_ref_;
  ::uvms::ActuatorCommand cmd_sample_;
  ::uvms::PlantState newest_state_;
  bool have_newest_state_ = false;
  ::uvms::Reference newest_ref_;
  bool have_newest_ref_ = false;
  ::uvms::Compensation newest_comp_;
  bool have_newest_comp_ = false;
  svc::StuckReport stuck_;  ///< lockstep "still waiting" lines
  std::uint64_t next_ = 0;  ///< next step to command
  std::uint64_t final_seen_ = 0;
  bool done_ = false;
  dds::PlantGoneWatch plant_gone_;
  bool final_state_missing_ = false;  ///< ended by plant_gone_, not by PlantState(N)

  std::uint64_t steps_ = 0;
  std::uint64_t waits_ = 0;           ///< loop wake-ups without a step to do
  std::uint64_t comp_waits_ = 0;      ///< steps that had to wait for Compensation(k)
  std::uint64_t stale_comp_ = 0;      ///< realtime: older compensation used
  std::uint64_t no_comp_ = 0;         ///< realtime: w != 0 and no compensation at all
  std::uint64_t expired_comp_ = 0;    ///< realtime: steps commanded as plain MPC, comp too old
  std::uint64_t expiry_episodes_ = 0; ///< realtime: times the compensation went too old
  bool comp_expired_ = false;
  std::uint64_t comp_max_age_steps_ = 0;
  std::uint64_t rejected_comps_ = 0;  ///< compensations with NaN/inf (dropped)
  std::uint64_t ring_overflow_ = 0;
  std::uint64_t rejected_refs_ = 0;   ///< references with NaN/inf (dropped)
  std::uint64_t skipped_states_ = 0;  ///< realtime: states superseded before computed
  std::uint64_t write_failures_ = 0;
  svc::DurationStats compute_;  ///< MpcLaw + combine [us]
  svc::DurationStats latency_;  ///< state seen -> command written [us]
  svc::DurationStats period_;   ///< between consecutive commands [us]
  svc::SteadyClock::time_point last_cmd_{};
  svc::SteadyClock::time_point state_seen_{};
};

}  // namespace uvms::mpcsvc
