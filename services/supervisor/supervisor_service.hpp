#pragma once
/// @file uvms-supervisor: the mode plan and runtime mode requests -> SupervisorStatus.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <uvms/dds/answered_requests.hpp>
#include <uvms/dds/run_end.hpp>
#include <uvms/svc/kit.hpp>

#include "health.hpp"
#include "planner.hpp"

namespace uvms::supervisor {

struct SupervisorOptions {
  std::string mode_plan;          ///< --mode-plan "0:mpc,10:rmpf" (else the scenario's)
  std::uint64_t lookahead = 8;    ///< --lookahead W [steps] (lockstep horizon)
  double status_hz = 10.0;        ///< realtime status rate [Hz]
};

class SupervisorService final : public svc::Service {
 public:
  explicit SupervisorService(const SupervisorOptions& options) : opts_(options) {}
  void configure(svc::Context& ctx) override;
  void open(svc::Context& ctx) override;
  int run(svc::Context& ctx) override;
  void finish(svc::Context& ctx) override;

 private:
  struct LatencyProbe {
    std::size_t applied_index = 0;  ///< into planner_->applied()
    bool done = false;
    double latency_us = 0.0;
    std::uint64_t command_step = 0;
  };

  void publish(svc::Context& ctx, std::uint64_t j);
  void handleRequest(svc::Context& ctx, const ::uvms::ModeRequest& req);
  void ack(const ::uvms::ModeRequest& req, bool accepted, const std::string& reason);
  void logNewSwitches(svc::Context& ctx);
  void checkCommands();
  /// Takes heartbeats, loop stats, compensation and references into the health table and
  /// publishes HealthStatus when due (4 Hz) or when force.
  void pollHealth(svc::Context& ctx, bool force);
  /// The health view of one plant state (loop progress, tracking error).
  void healthState(const ::uvms::PlantState& state);
  /// Realtime restart: the requests accepted earlier in this run (same --out, --run-id), from
  /// <out>/supervisor.journal.json, merged into the plan so the ramps come out identical.
  void loadJournal(svc::Context& ctx, std::vector<PlannedSwitch>& plan);
  void appendJournal(svc::Context& ctx, const PlannedSwitch& sw, std::uint64_t step);

  SupervisorOptions opts_;
  std::unique_ptr<Planner> planner_;
  std::size_t logged_ = 0;
  std::vector<LatencyProbe> probes_;
  std::unique_ptr<dds::Reader<::uvms::PlantState>> state_;
  std::unique_ptr<dds::Reader<::uvms::ModeRequest>> requests_;
  std::unique_ptr<dds::Reader<::uvms::ActuatorCommand>> commands_;
  std::unique_ptr<dds::Writer<::uvms::SupervisorStatus>> status_;
  std::unique_ptr<dds::Writer<::uvms::RequestAck>> acks_;
  std::unique_ptr<HealthTable> health_;
  std::unique_ptr<dds::Reader<::uvms::Heartbeat>> beats_;
  std::unique_ptr<dds::Reader<::uvms::LoopStats>> loop_stats_;
  std::unique_ptr<dds::Reader<::uvms::Compensation>> comps_;
  std::unique_ptr<dds::Reader<::uvms::Reference>> refs_;
  std::unique_ptr<dds::Writer<::uvms::HealthStatus>> health_writer_;
  svc::StepRing<std::array<double, 4>, 1024> ref_q_;  ///< reference positions by step
  ::uvms::HealthStatus health_sample_;
  svc::SteadyClock::time_point next_health_{};
  std::string last_unhealthy_;
  ::uvms::SupervisorStatus status_sample_;
  ::uvms::RequestAck ack_sample_;
  std::uint64_t states_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t ignored_ = 0;  ///< requests for other vehicles (not answered)
  std::uint64_t repeated_ = 0; ///< repeats of an answered request (answered again, not applied)
  dds::AnsweredRequests answered_;  ///< a retried request gets its ack again (journal too)
  std::uint64_t last_step_ = 0;
  bool finished_run_ = false;
  dds::PlantGoneWatch plant_gone_;
  bool final_state_missing_ = false;  ///< ended by plant_gone_, not by PlantState(N)
  std::uint32_t vehicle_id_ = 0;  ///< --vehicle-id (set in open)
  bool recovered_ = false;        ///< journal replayed: first status waits for a state
  nlohmann::json journal_ = nlohmann::json::array();
  svc::DurationStats react_;  ///< state arrival -> status written [us] (lockstep)
};

}  // namespace uvms::supervisor
