#pragma once
/// @file The plant participant: owns the true plant (uvms::plant::Plant), integrates it with
/// the commands and disturbances it receives and publishes PlantState (lockstep or realtime).
#include <cstdint>
#include <memory>

#include <uvms/plant/model.hpp>
#include <uvms/services/kit.hpp>
#include <uvms/sim/scenario.hpp>

#include "safety.hpp"

namespace uvms::services {

struct PlantServiceOptions {
  /// Readers of PlantState that must be matched before PlantState(0) goes out.
  int min_state_readers = 1;
  /// Extra wait after everything matched, so the peers' remaining endpoints match too [ms].
  int settle_ms = 250;
  /// Bounded wait for the last state to be acknowledged before exiting [ms].
  int ack_timeout_ms = 2000;
  /// Lockstep only: at most this many simulated seconds per wall second (0 = as fast as the
  /// services answer). Lets an operator act on a deterministic run at a human pace.
  double pace = 0.0;
};

class PlantService {
 public:
  PlantService(const Options& options, const PlantServiceOptions& plant_options,
               const sim::Scenario& scenario, dds::Participant& participant, dds::Waker& waker);
  /// Runs to the end of the scenario or a stop request, writes plant.stats.json; exit code.
  int run();

 private:
  int runLockstep();
  int runRealtime();
  bool waitForPeers();
  /// Realtime, after state 0: until every matched state reader acknowledged it and a command
  /// and a disturbance came back, or the ready timeout (then a warning). False = stop.
  bool waitForLoopClosed();
  void publishState(std::uint64_t step);
  /// Sorts the queued commands/disturbances: current one taken, future ones buffered,
  /// stale ones counted. `current` is the step the loop needs.
  void drainLockstep(std::uint64_t current);
  void writeStats(bool completed);
  /// Our vehicle and finite (then saturated into out): counted either way. False = drop it.
  bool admit(const ::uvms::ActuatorCommand& cmd, plant::Vec4& tau);
  bool admit(const ::uvms::DisturbanceApplied& d, plant::Vec4& force);
  /// Realtime fail-safe: engages the hold law when no fresh command came for the timeout,
  /// releases it on a fresh one (docs/reliability.md).
  void updateFailsafe(std::int64_t now_ns, std::uint64_t s);

  /// One fail-safe hold episode (realtime).
  struct HoldEpisode {
    std::uint64_t start_step = 0;   ///< first step integrated with the hold law
    std::uint64_t end_step = 0;     ///< first step back on the controller (0 = never)
    double detection_ms = 0.0;      ///< last fresh command arrived -> hold engaged
    double duration_ms = 0.0;       ///< hold engaged -> released (or end of run)
    std::int64_t start_ns = 0;
    bool ended = false;
  };

  Options options_;
  PlantServiceOptions plant_options_;
  sim::Scenario scenario_;
  dds::Waker& waker_;
  plant::Plant plant_;
  plant::State x_;
  std::uint64_t n_steps_ = 0;

  dds::Writer<::uvms::PlantState> state_writer_;
  StampedReader<::uvms::ActuatorCommand> cmd_reader_;
  dds::Reader<::uvms::DisturbanceApplied> dist_reader_;
  Telemetry telemetry_;

  ::uvms::PlantState state_msg_;
  ::uvms::ActuatorCommand cmd_msg_;
  ::uvms::DisturbanceApplied dist_msg_;
  StepBuffer<::uvms::ActuatorCommand> future_cmd_;
  StepBuffer<::uvms::DisturbanceApplied> future_dist_;
  bool have_cmd_ = false;
  bool have_dist_ = false;
  plant::Vec4 tau_ = plant::Vec4::Zero();   ///< command applied [N, N, N m, N m]
  plant::Vec4 tau_raw_ = plant::Vec4::Zero();  ///< the same command before saturation
  control::Actuation actuation_;  ///< what acted over the last step, sent with the next state
  plant::Vec4 dist_ = plant::Vec4::Zero();  ///< disturbance applied [N, N, N m, N m]
  std::uint64_t held_cmd_step_ = 0;
  bool any_cmd_ = false;
  std::uint64_t held_dist_step_ = 0;
  bool any_dist_ = false;

  std::vector<std::int64_t> publish_ns_;  ///< publish time of state k, ring by step
  double loop_start_unix_s_ = 0.0;  ///< wall clock at state 0 (0: not started)
  double loop_end_unix_s_ = 0.0;    ///< wall clock when the loop returned
  LoopCounters counters_;
  std::uint64_t stale_ = 0;       ///< commands/disturbances for steps already done
  std::uint64_t duplicates_ = 0;  ///< second sample for the step in hand
  std::uint64_t too_far_ = 0;     ///< future samples beyond the buffer (dropped)
  std::uint64_t waits_ = 0;       ///< 100 ms waits that timed out
  std::uint64_t foreign_ = 0;     ///< samples for another vehicle (ignored)
  GuardCounters cmd_guard_;       ///< commands: accepted / saturated / rejected (non-finite)
  GuardCounters dist_guard_;      ///< disturbances: the same
  HoldLaw hold_;
  bool in_hold_ = false;
  std::int64_t last_fresh_ns_ = 0;  ///< arrival of the newest command applied [ns]
  std::uint64_t hold_steps_ = 0;    ///< steps integrated with the hold law
  std::vector<HoldEpisode> episodes_;
  std::uint64_t last_step_ = 0;
  SampleSet latency_;  ///< state k published -> command k arrived [us]
  SampleSet jitter_;   ///< realtime: |period - nominal| [us]
  SampleSet step_time_;  ///< lockstep: state k -> state k+1 published [us]
};

}  // namespace uvms::services
