// uvms-recorder: records the vehicles of a distributed run (state, reference, command,
// compensation, disturbance, status) into the in-process CSV format, streaming, atomically:
// a runtime service (off the critical path) whose vehicles feed a StepJoiner each.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <type_traits>

#include <spdlog/spdlog.h>

#include <uvms/app/io.hpp>
#include <uvms/conversions/conversions.hpp>
#include <uvms/conversions/rules.hpp>
#include <uvms/conversions/scenario.hpp>
#include <uvms/recording/recorder.hpp>
#include <uvms/runtime/process.hpp>
#include <uvms/runtime/time.hpp>

namespace {

namespace rt = uvms::runtime;
using uvms::recording::RecordingEnd;

/// Hands the CSV's rows to the temp file at most `every` apart, so a follower of the file
/// (uvms-launch's status line and --stall-timeout, a test opening a window of steps) sees
/// the run go on in small steps. Rows reach the CSV itself only at commit.
class FlushingSink final : public uvms::sim::SampleSink {
 public:
  FlushingSink(uvms::io::CsvWriter& csv, std::chrono::milliseconds every) : csv_(csv), every_(every) {}
  void consume(const uvms::sim::Sample& s) override {
    csv_.consume(s);
    const auto now = std::chrono::steady_clock::now();
    if (now - flushed_ < every_) return;
    flushed_ = now;
    csv_.flush();  // a failed write is kept by the writer and reported at commit
  }

 private:
  uvms::io::CsvWriter& csv_;
  std::chrono::milliseconds every_;
  std::chrono::steady_clock::time_point flushed_ = std::chrono::steady_clock::now();
};

struct RecorderArgs {
  std::string csv;
  std::string duration_text = "0";
  double duration = 0.0;
  std::string ready_file;
};

class RecorderVehicle final : public rt::Vehicle {
 public:
  RecorderVehicle(rt::Process& p, std::size_t index, const uvms::recording::RecorderOptions& options,
                  const std::string& csv, const uvms::conversions::Limits& limits)
      : Vehicle(p, index),
        state_("PlantState", 4096),
        ref_("Reference", 4096),
        cmd_("ActuatorCommand", 4096),
        comp_("Compensation", 4096),
        dist_("DisturbanceApplied", 4096),
        status_("SupervisorStatus"),
        csv_path_(csv),
        csv_(csv),
        sink_(csv_, std::chrono::milliseconds(100)),
        joiner_(options.join, sink_),
        end_(options) {
    // Every sample passes its type's rules and a step window before the joiner sees it: an
    // invalid or far-future one is counted (stats file, "rejected") and never recorded.
    state_.rules = uvms::conversions::rules<::uvms::PlantState>(limits);
    ref_.rules = uvms::conversions::rules<::uvms::Reference>(limits);
    cmd_.rules = uvms::conversions::rules<::uvms::ActuatorCommand>(limits);
    comp_.rules = uvms::conversions::rules<::uvms::Compensation>(limits);
    dist_.rules = uvms::conversions::rules<::uvms::DisturbanceApplied>(limits);
    status_.rules = uvms::conversions::rules<::uvms::SupervisorStatus>(limits);
    for (rt::InputBase* in : std::initializer_list<rt::InputBase*>{&state_, &ref_, &cmd_, &comp_, &dist_, &status_}) {
      in->setLastStep(p.steps());
      if (!p.lockstep()) in->followNewest(p.stepPeriodNs());
    }
    state_.window().setAhead(rt::kStateAhead);
    cmd_.window().setAhead(rt::kStateAhead);
    comp_.window().setAhead(rt::kStateAhead);
    ref_.window().setAhead(rt::kPromiseAhead);
    dist_.window().setAhead(rt::kPromiseAhead);
    p.port<::uvms::PlantState>(rt::kPlantStateTopic).attach(*this, state_);
    p.port<::uvms::Reference>(rt::kReferenceTopic).attach(*this, ref_);
    p.port<::uvms::ActuatorCommand>(rt::kActuatorCommandTopic).attach(*this, cmd_);
    p.port<::uvms::Compensation>(rt::kCompensationTopic).attach(*this, comp_);
    p.port<::uvms::DisturbanceApplied>(rt::kDisturbanceAppliedTopic).attach(*this, dist_);
    p.port<::uvms::SupervisorStatus>(rt::kSupervisorStatusTopic).attach(*this, status_);
    end_.start(rt::monoNs());
  }

  void start(std::int64_t now) override { wakeAt(now + rt::kNsPerSec / 10); }

  void onSample(rt::InputBase& input, std::int64_t now) override {
    if (&input == &status_) {
      last_mode_ = status_.last().mode();
      switch_count_ = status_.last().switch_count();
      return;
    }
    // The state stream goes last in each batch, so a row's other parts are in before its
    // state can close it (real time).
    const bool state = &input == &state_;
    feed(ref_);
    feed(dist_);
    feed(comp_);
    feed(cmd_);
    feed(state_);
    end_.fed(state, now);
    // The heartbeat's step: the supervisor judges the recorder's progress by it.
    if (state && newest_state_ > telemetry_.step) {
      telemetry_.step = newest_state_;
      progressed();
    }
    check(now);
  }

  void onWake(std::int64_t now) override {
    check(now);
    if (!done()) wakeAt(now + rt::kNsPerSec / 10);
  }

  void finish() override {
    joiner_.finish();
    const auto& c = joiner_.counters();
    try {
      csv_.commit();
    } catch (const std::exception& e) {
      spdlog::error("cannot write {}: {}", csv_path_, e.what());
      failed_ = true;
    }
    spdlog::info("{} rows ({} incomplete, {} without compensation, {} skipped){}", csv_.rows(), c.incomplete_rows,
                 c.missing_compensation, c.skipped_rows, process().stopping() ? " (stopped)" : "");
  }

  void stats(nlohmann::json& j) const override {
    const auto& c = joiner_.counters();
    j["csv"] = csv_path_;
    j["complete"] = complete_;
    j["stopped_by_signal"] = process().stopping() && !done();
    j["rows"] = csv_.rows();
    j["incomplete_rows"] = c.incomplete_rows;
    j["missing_compensation"] = c.missing_compensation;
    j["skipped_rows"] = c.skipped_rows;
    j["joined_at_step"] = c.joined_at;
    j["stale_samples"] = c.stale;
    j["duplicate_samples"] = c.duplicates;
    j["received"] = {{"state", state_.received()},      {"reference", ref_.received()},
                     {"command", cmd_.received()},      {"compensation", comp_.received()},
                     {"disturbance", dist_.received()}, {"status", status_.received()}};
    j["refused_beyond_window"] = refused_;
    j["last_mode"] = uvms::conversions::toString(last_mode_);
    j["switch_count"] = switch_count_;
  }

  /// The recording is incomplete (and the run was not stopped): exit 1.
  bool incomplete() const { return failed_ || (!complete_ && !process().stopping()); }

 private:
  template <class T>
  void feed(rt::EventInput<T>& in) {
    T s;
    while (in.pop(s)) {
      joiner_.joinLate(s.step());
      // Lockstep streams of one vehicle cannot be a window apart (each step waits for the
      // one before), so a refusal means a sample from outside the run: counted, dropped.
      if (!joiner_.accepts(s.step()) || !joiner_.add(s)) ++refused_;
      else if constexpr (std::is_same_v<T, ::uvms::PlantState>) newest_state_ = std::max(newest_state_, s.step());
    }
  }
  void check(std::int64_t now) {
    const RecordingEnd::State s = end_.check(joiner_, now);
    if (s == RecordingEnd::State::kRunning) return;
    complete_ = s == RecordingEnd::State::kComplete;
    if (s == RecordingEnd::State::kNoState) spdlog::error("no plant state received: nothing to record");
    markDone();
  }

  rt::EventInput<::uvms::PlantState> state_;
  rt::EventInput<::uvms::Reference> ref_;
  rt::EventInput<::uvms::ActuatorCommand> cmd_;
  rt::EventInput<::uvms::Compensation> comp_;
  rt::EventInput<::uvms::DisturbanceApplied> dist_;
  rt::LatestInput<::uvms::SupervisorStatus> status_;
  std::string csv_path_;
  uvms::io::CsvWriter csv_;
  FlushingSink sink_;
  uvms::recording::StepJoiner joiner_;
  RecordingEnd end_;
  std::uint64_t refused_ = 0;
  std::uint64_t newest_state_ = 0;
  ::uvms::Mode last_mode_ = ::uvms::MODE_MPC;
  std::uint32_t switch_count_ = 0;
  bool complete_ = false;
  bool failed_ = false;
};

class RecorderService final : public rt::Service {
 public:
  rt::ServiceInfo info() const override {
    // UDP only: twice a soak's recorder (the reader of every topic) aborted on a Fast DDS
    // SHM lock timeout (boost interprocess) after 17 and 33 min at load 8-20.
    return {"recorder", "uvms-recorder: record a distributed run into the in-process CSV format", rt::Path::kOffPath,
            false};
  }
  void addOptions(rt::CommandLine& cl) override {
    cl.app().add_option("--csv", args_.csv, "CSV to write (default <out>/recording.csv); {id}: the vehicle id");
    cl.app().add_option("--duration", args_.duration_text,
                        "Real time: stop after this many wall seconds from the first state (0: at the final state)");
    cl.app().add_option("--ready-file", args_.ready_file,
                        "Created once the readers exist; FILE.matched once every writer but the plant's matched");
    cl.check([this, &cl] {
      args_.duration = rt::parseNumber("--duration", args_.duration_text, 0.0, 86400.0);
      (void)cl;
    });
  }
  void configure(rt::Process& process) override {
    scenario_ = uvms::conversions::loadScenario(process.options().scenario);
    process.setRun(static_cast<std::uint64_t>(scenario_.steps()), scenario_.dt);
    if (args_.csv.empty()) args_.csv = process.options().out + "/recording.csv";
    if (process.vehicleCount() > 1 && args_.csv.find("{id}") == std::string::npos)
      throw std::invalid_argument("--csv: must contain {id} when --vehicles > 1, so each vehicle writes its own "
                                  "files (got '" + args_.csv + "')");
    options_.join.clock = process.lockstep() ? uvms::recording::Clock::kLockstep : uvms::recording::Clock::kRealtime;
    options_.join.final_step = scenario_.steps();
    options_.duration = std::chrono::milliseconds(static_cast<long>(args_.duration * 1000.0));
  }
  void open(rt::Process& process) override {
    process.port<::uvms::PlantState>(rt::kPlantStateTopic);
    process.port<::uvms::Reference>(rt::kReferenceTopic);
    process.port<::uvms::ActuatorCommand>(rt::kActuatorCommandTopic);
    process.port<::uvms::Compensation>(rt::kCompensationTopic);
    process.port<::uvms::DisturbanceApplied>(rt::kDisturbanceAppliedTopic);
    process.port<::uvms::SupervisorStatus>(rt::kSupervisorStatusTopic);
  }
  std::unique_ptr<rt::Vehicle> makeVehicle(rt::Process& process, std::size_t index) override {
    options_.vehicle_id = process.vehicleId(index);
    spdlog::info("recording vehicle {} on domain {} ({}, {} steps)", options_.vehicle_id, process.options().domain,
                 rt::clockName(process.clock()), scenario_.steps());
    return std::make_unique<RecorderVehicle>(process, index, options_,
                                             rt::forVehicle(args_.csv, process.vehicleId(index)),
                                             uvms::conversions::limitsOf(scenario_));
  }
  bool startup(rt::Process& process) override {
    if (!args_.ready_file.empty()) uvms::io::writeFileAtomic(args_.ready_file, "ready\n");
    (void)process;
    return true;
  }
  void poll(rt::Process& process) override {
    // The lockstep topics are VOLATILE towards a reader that matched late: the launcher
    // starts the plant (which starts the loop) only once this file says every other
    // writer matched, so no step-0 sample is written before the recorder can receive it.
    if (matched_written_ || args_.ready_file.empty()) return;
    for (const auto* t : {&rt::kReferenceTopic, &rt::kActuatorCommandTopic, &rt::kCompensationTopic,
                          &rt::kDisturbanceAppliedTopic, &rt::kSupervisorStatusTopic})
      if (process.portOf(*t)->matched() < 1) return;
    spdlog::info("every writer but the plant's matched");
    uvms::io::writeFileAtomic(args_.ready_file + ".matched", "matched\n");
    matched_written_ = true;
  }
  int exitCode(rt::Process& process) override {
    for (std::size_t i = 0; i < process.vehicleCount(); ++i)
      if (static_cast<RecorderVehicle&>(process.vehicle(i)).incomplete()) return rt::kExitFailed;
    return rt::kExitOk;
  }

 private:
  uvms::sim::Scenario scenario_;
  RecorderArgs args_;
  uvms::recording::RecorderOptions options_;
  bool matched_written_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  RecorderService service;
  return rt::run(service, argc, argv);
}
