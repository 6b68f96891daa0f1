// uvms-recorder: records one vehicle (or, with --vehicles N, N) of a distributed run (state, reference, command,
// compensation, disturbance, status) into the in-process CSV format, streaming, atomically.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/dds/conversions.hpp>
#include <uvms/dds/lifecycle.hpp>
#include <uvms/dds/participant.hpp>
#include <uvms/dds/vehicle_host.hpp>
#include <uvms/recording/recorder.hpp>

namespace {

struct Options {
  std::string scenario;
  std::uint32_t vehicle_id = 0;
  int vehicles = 1;
  std::string clock;
  double rate_hz = 1000.0;
  std::string log_level;
  std::string out = ".";
  std::string run_id;
  std::string csv;
  double duration = 0.0;
  std::string ready_file;
  std::string qos;
  long domain = -1;
};

/// Hands the CSV's rows to the temp file at most `every` apart, so a follower of the file
/// (uvms-launch's status line and its --stall-timeout, a test opening a window of steps)
/// sees the run go on in small steps: at 0.1 s, about 200 rows of a fast lockstep run;
/// without it the 1 MiB buffer held about 4 s of a 1 kHz run. Rows still reach run.csv
/// only at commit.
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

// The scenario's optional top-level "clock" ("lockstep"|"realtime"); "" when absent.
std::string scenarioClock(const std::string& path) {
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_object() && j.contains("clock") && j.at("clock").is_string())
    return j.at("clock").get<std::string>();
  return {};
}

nlohmann::json statsJson(const Options& o, const uvms::recording::RecordResult& r, long rows) {
  const auto& c = r.join;
  return {{"service", "recorder"},
          {"run_id", o.run_id},
          {"vehicle_id", o.vehicle_id},
          {"clock", o.clock},
          {"csv", o.csv},
          {"complete", r.complete},
          {"stopped_by_signal", r.stopped},
          {"rows", rows},
          {"incomplete_rows", c.incomplete_rows},
          {"missing_compensation", c.missing_compensation},
          {"skipped_rows", c.skipped_rows},
          {"joined_at_step", c.joined_at},
          {"stale_samples", c.stale},
          {"duplicate_samples", c.duplicates},
          {"received",
           {{"state", r.received[0]},
            {"reference", r.received[1]},
            {"command", r.received[2]},
            {"compensation", r.received[3]},
            {"disturbance", r.received[4]},
            {"status", r.received[5]}}},
          {"last_mode", uvms::dds::to_string(r.last_mode)},
          {"switch_count", r.switch_count},
          {"wall_seconds", r.wall_seconds}};
}

// Files of one vehicle's run that several vehicles share: the ready file once every
// vehicle's readers exist, FILE.matched once every vehicle's writers (but the plants')
// matched. With one vehicle, exactly the single recorder's behaviour.
class ReadyFiles {
 public:
  ReadyFiles(std::string ready_file, int vehicles) : file_(std::move(ready_file)), left_ready_(vehicles), left_matched_(vehicles) {}
  void readersExist() {
    if (!file_.empty() && --left_ready_ == 0) uvms::io::writeFileAtomic(file_, "ready\n");
  }
  void writersMatched() {
    if (file_.empty() || --left_matched_ != 0) return;
    spdlog::info("every writer but the plant's matched");
    uvms::io::writeFileAtomic(file_ + ".matched", "matched\n");
  }
  bool wanted() const { return !file_.empty(); }

 private:
  std::string file_;
  std::atomic<int> left_ready_;
  std::atomic<int> left_matched_;
};

// Records one vehicle (o.vehicle_id, o.csv, o.out its own) until its final state, the
// duration or a stop. Returns the exit code: 1 when the recording is incomplete.
int recordVehicle(const Options& o, const uvms::sim::Scenario& scenario,
                  uvms::dds::Participant& participant, uvms::dds::Waker& waker,
                  ReadyFiles& ready) {
  uvms::recording::RecorderOptions ropts;
  ropts.vehicle_id = o.vehicle_id;
  ropts.join.clock = o.clock == "realtime" ? uvms::recording::Clock::kRealtime
                                           : uvms::recording::Clock::kLockstep;
  ropts.join.final_step = scenario.steps();
  ropts.duration = std::chrono::milliseconds(static_cast<long>(o.duration * 1000.0));
  if (ready.wanted()) ropts.on_writers_matched = [&ready] { ready.writersMatched(); };
  int code = 0;
  uvms::io::CsvWriter csv(o.csv);
  FlushingSink sink(csv, std::chrono::milliseconds(100));
  uvms::recording::Recorder recorder(participant, waker, ropts, sink);
  ready.readersExist();
  spdlog::info("recording vehicle {} on domain {} ({}, {} steps) into {}", o.vehicle_id, o.domain,
               o.clock, scenario.steps(), o.csv);
  const uvms::recording::RecordResult r = recorder.run();
  csv.commit();
  const auto& c = r.join;
  spdlog::info("{} rows ({} incomplete, {} without compensation, {} skipped) in {:.2f} s{}",
               csv.rows(), c.incomplete_rows, c.missing_compensation, c.skipped_rows,
               r.wall_seconds, r.stopped ? " (stopped by signal)" : "");
  if (!r.complete && !r.stopped) code = 1;
  if (!o.out.empty()) {
    std::filesystem::create_directories(o.out);
    uvms::io::writeFileAtomic(o.out + "/recorder.stats.json",
                              statsJson(o, r, csv.rows()).dump(2) + "\n");
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  uvms::dds::Waker waker;
  uvms::dds::SignalWatcher signals(waker);  // before any thread

  Options o;
  CLI::App app{"uvms-recorder: record a distributed run into the in-process CSV format"};
  app.add_option("--scenario", o.scenario, "Scenario JSON (dt, duration)")->required();
  app.add_option("--vehicle-id", o.vehicle_id, "Vehicle to record (the first with --vehicles)");
  app.add_option("--vehicles", o.vehicles,
                 "Record N vehicles (ids --vehicle-id..+N-1) in this one process, a thread each; "
                 "--csv and --out must then hold {id}");
  app.add_option("--clock", o.clock, "lockstep|realtime (default: scenario, else lockstep)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--rate-hz", o.rate_hz, "Realtime loop rate (unused: the recorder follows the plant)");
  app.add_option("--log-level", o.log_level, "trace|debug|info|warn|error (default $UVMS_LOG_LEVEL)");
  app.add_option("--out", o.out, "Folder for recorder.stats.json");
  app.add_option("--run-id", o.run_id, "Tag written into the stats");
  app.add_option("--csv", o.csv, "CSV to write (default <out>/recording.csv)");
  app.add_option("--duration", o.duration, "Realtime: stop after this many wall seconds (0: at the final state)");
  app.add_option("--ready-file", o.ready_file, "Created once the readers exist; FILE.matched once every writer but the plant's matched");
  app.add_option("--qos", o.qos, "Fast DDS XML profiles (default $FASTRTPS_DEFAULT_PROFILES_FILE)");
  app.add_option("--domain", o.domain, "DDS domain (default $UVMS_DDS_DOMAIN or 0)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "uvms-recorder: %s (see --help)\n", e.what());
    return 2;
  }

  uvms::sim::Scenario scenario;
  try {
    uvms::dds::setup_logging("recorder", o.log_level);
    scenario = uvms::config::loadScenarioFile(o.scenario);
    if (o.clock.empty()) o.clock = scenarioClock(o.scenario);
    if (o.clock.empty()) o.clock = "lockstep";
    if (o.clock != "lockstep" && o.clock != "realtime")
      throw uvms::config::ConfigError(o.scenario + ": clock: must be lockstep or realtime (got " + o.clock + ")");
    if (o.csv.empty()) o.csv = o.out + "/recording.csv";
    for (const auto& [option, value] : {std::pair<std::string, std::string>{"--csv", o.csv},
                                        {"--out", o.out}})
      if (std::string err = uvms::dds::check_hosted(option, value, o.vehicles); !err.empty())
        throw uvms::config::ConfigError(err);
    if (o.domain < 0) {
      const char* env = std::getenv("UVMS_DDS_DOMAIN");
      o.domain = (env != nullptr && *env != '\0') ? std::strtol(env, nullptr, 10) : 0;
    }
    if (o.domain < 0 || o.domain > 232)
      throw uvms::config::ConfigError("domain: must be 0..232 (got " + std::to_string(o.domain) + ")");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-recorder: %s\n", e.what());
    return 2;
  }

  try {
    uvms::dds::ParticipantOptions popts;
    popts.domain_id = static_cast<std::uint32_t>(o.domain);
    popts.name = "uvms_recorder";
    popts.qos_file = o.qos;
    ReadyFiles ready(o.ready_file, o.vehicles);
    if (o.vehicles == 1) {
      popts.stream_vehicle = o.vehicle_id;  // it records one vehicle
      auto participant = std::make_unique<uvms::dds::Participant>(popts);
      const int code = recordVehicle(o, scenario, *participant, waker, ready);
      participant.reset();
      return code;
    }
    // --vehicles N: one participant, a view and a recorder thread per vehicle.
    auto host = std::make_unique<uvms::dds::Participant>(popts);
    const auto n = static_cast<std::size_t>(o.vehicles);
    std::vector<std::unique_ptr<uvms::dds::Participant>> views;
    std::vector<Options> per(n, o);
    for (std::size_t i = 0; i < n; ++i) {
      per[i].vehicle_id = o.vehicle_id + static_cast<std::uint32_t>(i);
      per[i].csv = uvms::dds::for_vehicle(o.csv, per[i].vehicle_id);
      per[i].out = uvms::dds::for_vehicle(o.out, per[i].vehicle_id);
      views.push_back(std::make_unique<uvms::dds::Participant>(*host, per[i].vehicle_id));
    }
    const auto wakers = uvms::dds::make_wakers(n);
    const int code = uvms::dds::run_vehicle_threads(
        waker, wakers, o.vehicle_id, [&](std::size_t i, uvms::dds::Waker& w) {
          return recordVehicle(per[i], scenario, *views[i], w, ready);
        });
    views.clear();
    host.reset();
    return code;
  } catch (const uvms::dds::DdsError& e) {
    std::fprintf(stderr, "uvms-recorder: dds: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvms-recorder: %s\n", e.what());
    return 1;
  }
}
