#pragma once
/// @file uvms-fuzzy: the compensator (perturbation estimator + fuzzy) -> Compensation.
#include <cstdint>
#include <memory>

#include <uvms/control/rmpf.hpp>
#include <uvms/dds/run_end.hpp>
#include <uvms/svc/kit.hpp>

namespace uvms::fuzzysvc {

class FuzzyService final : public svc::Service {
 public:
  void configure(svc::Context& ctx) override;
  void open(svc::Context& ctx) override;
  int run(svc::Context& ctx) override;
  /// True (and logged) once every step is compensated and the plant left without PlantState(N).
  bool plantLeftAfterLastStep(std::uint64_t n);
  void finish(svc::Context& ctx) override;

 private:
  void drain(svc::Context& ctx);
  // Lockstep flow control: states and references are taken at most 200 / 450 steps ahead of
  // next_ (the step rings' capacity); beyond that they wait in DDS.
  bool takesStates(bool lockstep) const {
    return !lockstep || !have_newest_state_ || newest_state_.step() < next_ + 200;
  }
  bool takesRefs(bool lockstep) const {
    return !lockstep || !have_newest_ref_ || newest_ref_.step() < next_ + 450;
  }
  void computeAndPublish(svc::Context& ctx, const ::uvms::PlantState& s,
                         const ::uvms::Reference& ref, double w, ::uvms::Mode mode,
                         std::uint64_t hold_start);

  std::unique_ptr<rmpf::Compensator> comp_;
  std::unique_ptr<dds::Reader<::uvms::PlantState>> state_;
  std::unique_ptr<dds::Reader<::uvms::Reference>> ref_;
  std::unique_ptr<dds::Reader<::uvms::SupervisorStatus>> status_;
  std::unique_ptr<dds::Writer<::uvms::Compensation>> out_;

  svc::StepRing<::uvms::PlantState, 256> states_;
  svc::StepRing<::uvms::Reference, 512> refs_;
  svc::StatusTracker tracker_;
  svc::HoldReference hold_;
  control::Reference held_ref_;
  ::uvms::Compensation sample_;
  ::uvms::PlantState newest_state_;
  bool have_newest_state_ = false;
  ::uvms::Reference newest_ref_;
  bool have_newest_ref_ = false;
  std::uint64_t next_ = 0;
  bool done_ = false;
  dds::PlantGoneWatch plant_gone_;
  bool final_state_missing_ = false;  ///< ended by plant_gone_, not by PlantState(N)

  std::uint64_t steps_ = 0;
  std::uint64_t waits_ = 0;
  // Per-stream receipt (this vehicle's samples), to tell which input a stuck step lacks.
  std::uint64_t states_in_ = 0, refs_in_ = 0;
  std::int64_t first_state_ = -1, first_ref_ = -1;  ///< first step received; -1: none
  svc::StuckReport stuck_;                          ///< lockstep "still waiting" lines
  std::uint64_t ring_overflow_ = 0;
  std::uint64_t rejected_refs_ = 0;  ///< references with NaN/inf (dropped)
  std::uint64_t skipped_states_ = 0;
  std::uint64_t write_failures_ = 0;
  std::uint64_t stale_refs_ = 0;
  svc::DurationStats compute_;
  svc::DurationStats latency_;
  svc::DurationStats period_;
  svc::SteadyClock::time_point last_out_{};
  svc::SteadyClock::time_point state_seen_{};
};

}  // namespace uvms::fuzzysvc
