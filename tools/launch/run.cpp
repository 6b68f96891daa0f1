#include "run.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>

#include <uvms/runtime/current_run.hpp>
#include <uvms/runtime/parse.hpp>
#include <uvms/runtime/participant_slot.hpp>
#include <uvms/runtime/shm.hpp>

#include "process.hpp"
#include "progress.hpp"

namespace uvms::launch {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double secondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

json readJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot open " + path);
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw std::invalid_argument(path + ": not a JSON object");
  return j;
}

// --clock, else the scenario's "clock", else lockstep (not yet validated).
std::string runClock(const RunConfig& cfg, const json& scenario) {
  if (!cfg.clock.empty()) return cfg.clock;
  if (scenario.contains("clock") && scenario["clock"].is_string())
    return scenario["clock"].get<std::string>();
  return "lockstep";
}

// --security DIR: every file a launched process will read (docs/security.md), so a bad
// folder is one usage error before anything starts. Returns "" or the error; abs = DIR made absolute.
std::string checkSecurityDir(const std::string& dir, const std::vector<std::string>& identities,
                             std::string& abs) {
  std::error_code ec;
  abs = fs::absolute(dir, ec).lexically_normal().string();
  std::vector<std::string> files = {"identity_ca.pem", "permissions_ca.pem", "governance.p7s"};
  for (const auto& id : identities)
    for (const char* f : {"identity.pem", "identity.key", "permissions.p7s"})
      files.push_back(id + "/" + f);
  for (const auto& f : files)
    if (!fs::is_regular_file(fs::path(abs) / f, ec))
      return "--security: " + (fs::path(abs) / f).string() +
             " not found (need a folder written by tools/security/gen-credentials)";
  return "";
}

}  // namespace

const std::vector<std::string>& serviceNames() {
  static const std::vector<std::string> names = {"supervisor", "reference", "disturbance",
                                                 "fuzzy",      "mpc",       "plant"};
  return names;
}

bool restartPolicy(const RunConfig& cfg, const std::string& name) {
  bool restart = name != "plant" && name != "recorder";
  for (const std::string& r : cfg.restart) {
    const auto eq = r.find('=');
    const std::string who = r.substr(0, eq);
    const std::string what = eq == std::string::npos ? "" : r.substr(eq + 1);
    const auto& names = serviceNames();
    if ((who != "recorder" && std::find(names.begin(), names.end(), who) == names.end()) ||
        (what != "restart" && what != "stop"))
      throw std::invalid_argument("--restart: '" + r + "' must be SERVICE=restart|stop with SERVICE one of "
                                  "recorder, supervisor, reference, disturbance, fuzzy, mpc, plant");
    if (who == name) restart = what == "restart";
  }
  return restart;
}

json parseModePlan(const std::string& plan) {
  json out = json::array();
  std::stringstream ss(plan);
  std::string item;
  double previous = 0.0;
  while (std::getline(ss, item, ',')) {
    const auto colon = item.find(':');
    if (colon == std::string::npos)
      throw std::invalid_argument("--mode-plan: '" + item + "' is not TIME:MODE (e.g. 0:mpc,10:rmpf)");
    const std::string time_text = item.substr(0, colon);
    const std::string mode = item.substr(colon + 1);
    char* end = nullptr;
    const double time = std::strtod(time_text.c_str(), &end);
    if (end == time_text.c_str() || *end != '\0' || !std::isfinite(time) || time < previous)
      throw std::invalid_argument("--mode-plan: time '" + time_text +
                                  "' must be a number >= 0, non-decreasing");
    if (mode != "mpc" && mode != "rmpf")
      throw std::invalid_argument("--mode-plan: mode '" + mode + "' must be mpc or rmpf");
    previous = time;
    out.push_back({{"time", time}, {"mode", mode}});
  }
  if (out.empty()) throw std::invalid_argument("--mode-plan: empty (e.g. 0:mpc,10:rmpf)");
  return out;
}

LateStart parseLate(const std::string& text) {
  const auto colon = text.find(':');
  LateStart late;
  if (colon != std::string::npos) {
    late.service = text.substr(0, colon);
    char* end = nullptr;
    const std::string num = text.substr(colon + 1);
    late.seconds = std::strtod(num.c_str(), &end);
    if (end != num.c_str() && *end == '\0' && late.seconds >= 0.0 && late.seconds <= 3600.0) {
      const auto& names = serviceNames();
      if (std::find(names.begin(), names.end(), late.service) != names.end()) return late;
    }
  }
  throw std::invalid_argument("--late: '" + text +
                              "' must be SERVICE:SECONDS, SERVICE one of supervisor, reference, "
                              "disturbance, fuzzy, mpc, plant; 0 <= SECONDS <= 3600");
}

std::string exactNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

int runDomain(int option) {
  if (option > static_cast<int>(uvms::runtime::kMaxDomain))
    throw uvms::runtime::UsageError("--domain: must be a whole number 0.." +
                                    std::to_string(uvms::runtime::kMaxDomain) + " (got " +
                                    std::to_string(option) + ")");
  if (option >= 0) return option;
  if (const auto env = uvms::runtime::domainFromEnvironment()) return static_cast<int>(*env);
  // 1..9 and 230..232: outside the blocks the tests claim (10..229, docs/testing.md), so a
  // run started without a domain never meets a test's participants; 0 is the containers'.
  // The first one no live participant of this host uses, from a pid-based start, so two
  // runs started without a domain never share one.
  static constexpr int kFree[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 230, 231, 232};
  constexpr std::size_t n = sizeof kFree / sizeof kFree[0];
  const std::size_t start = static_cast<std::size_t>(getpid()) % n;
  const std::set<std::string> shm_in_use = uvms::shm::namesInUse();
  for (std::size_t i = 0; i < n; ++i) {
    const int d = kFree[(start + i) % n];
    if (!uvms::runtime::domainInUse("/dev/shm", static_cast<std::uint32_t>(d), uvms::runtime::PortNumbers{},
                                    shm_in_use))
      return d;
  }
  spdlog::warn("every domain a launcher picks (1..9, 230..232) has live participants; sharing domain {} "
               "(give --domain to choose)", kFree[start]);
  return kFree[start];
}

std::string selfDir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  buf[n] = '\0';
  return fs::path(buf).parent_path().string();
}

namespace {

int runOnce(const RunConfig& cfg, json* report_out) {
  const auto t0 = Clock::now();
  // --- configure: everything checked before any process starts.
  const std::string bin = cfg.bin_dir.empty() ? selfDir() : cfg.bin_dir;
  std::vector<std::string> executables = {"uvms-recorder"};
  for (const auto& s : serviceNames()) executables.push_back("uvms-" + s);
  for (const auto& e : executables) {
    if (access((bin + "/" + e).c_str(), X_OK) != 0) {
      spdlog::error("cannot start: {}/{} not found or not executable (build it)", bin, e);
      return kCannotStart;
    }
  }
  json scenario_json;
  try {
    scenario_json = readJson(cfg.scenario);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kUsage;
  }
  if (!cfg.mode_plan.empty()) {
    try {
      scenario_json["mode_plan"] = parseModePlan(cfg.mode_plan);
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      return kUsage;
    }
  }
  const std::string clock = runClock(cfg, scenario_json);
  if (clock != "lockstep" && clock != "realtime") {
    spdlog::error("clock: must be lockstep or realtime (got '{}')", clock);
    return kUsage;
  }
  int domain = 0;
  try {
    domain = runDomain(cfg.domain);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kUsage;
  }
  std::string security_dir;
  if (!cfg.security_dir.empty()) {
    std::vector<std::string> identities = serviceNames();
    identities.push_back("recorder");
    if (std::string err = checkSecurityDir(cfg.security_dir, identities, security_dir); !err.empty()) {
      spdlog::error("{}", err);
      return kUsage;
    }
  }
  // --vehicles N --hosting shared: every process serves all N (--vehicles N), each vehicle's
  // files in <out>/vehicle-<id>/ (the layout of per-vehicle hosting), the logs in <out>/logs/.
  const bool shared = cfg.vehicles > 1;
  const std::uint32_t last_id = cfg.vehicle_id + static_cast<std::uint32_t>(cfg.vehicles) - 1;
  const std::string vehicle_dir = cfg.out + "/vehicle-{id}";
  const std::string stats_dir = shared ? vehicle_dir + "/stats" : cfg.out + "/stats";
  std::error_code ec;
  fs::create_directories(cfg.out + "/logs", ec);
  fs::create_directories(cfg.out + "/stats", ec);
  for (std::uint32_t id = cfg.vehicle_id; shared && !ec && id <= last_id; ++id)
    fs::create_directories(cfg.out + "/vehicle-" + std::to_string(id) + "/stats", ec);
  if (ec) {
    spdlog::error("cannot create {}: {}", cfg.out, ec.message());
    return kCannotStart;
  }
  const std::string scenario_copy = cfg.out + "/scenario.json";
  try {
    uvms::io::writeFileAtomic(scenario_copy, scenario_json.dump(2) + "\n");
    (void)uvms::config::loadScenarioFile(scenario_copy);  // same validation the services do
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kUsage;
  }
  const std::string run_id = cfg.run_id.empty()
                                 ? fs::path(cfg.out).filename().string() + "-" + std::to_string(getpid())
                                 : cfg.run_id;
  const std::string ready_file = cfg.out + "/stats/recorder.ready";
  fs::remove(ready_file, ec);
  fs::remove(ready_file + ".matched", ec);

  std::vector<std::pair<std::string, std::string>> env = {
      {"UVMS_DDS_DOMAIN", std::to_string(domain)}, {"UVMS_RUN_ID", run_id}};
  if (!cfg.qos.empty()) env.emplace_back("UVMS_QOS_FILES", cfg.qos);
  if (!security_dir.empty()) env.emplace_back("UVMS_DDS_SECURITY_DIR", security_dir);

  // Start-up of a fleet is long on a small machine: the bounded waits of the services for
  // their peers grow with it. Secured: every pair of participants runs a PKI-DH handshake
  // before any endpoint matches (over 30 s for 8 participants on a loaded 2-core machine).
  const int fleet = std::max(cfg.fleet_size, cfg.vehicles);
  int ready_s = fleet > 1 ? 30 + 5 * fleet : 30;
  if (!security_dir.empty()) ready_s = std::max(ready_s, 90);
  // One argument set for every process: the runtime gives every service the same options.
  auto commonArgs = [&](const std::string& exe) {
    std::vector<std::string> a = {bin + "/" + exe,  "--scenario", scenario_copy,
                                  "--vehicle-id",   std::to_string(cfg.vehicle_id),
                                  "--clock",        clock,
                                  "--rate-hz",      exactNumber(cfg.rate_hz),
                                  "--out",          stats_dir,
                                  "--run-id",       run_id,
                                  "--ready-timeout", std::to_string(ready_s)};
    auto opt = [&](const char* name, const std::string& value) {
      if (value.empty()) return;
      a.push_back(name);
      a.push_back(value);
    };
    if (shared) opt("--vehicles", std::to_string(cfg.vehicles));
    opt("--log-level", cfg.log_level);
    if (cfg.rt_priority > 0) opt("--rt-priority", std::to_string(cfg.rt_priority));
    if (cfg.offpath_nice > 0) opt("--offpath-nice", std::to_string(cfg.offpath_nice));
    opt("--cpu-affinity", cfg.cpu_affinity);
    return a;
  };

  std::vector<Child> children;
  children.reserve(1 + serviceNames().size());
  {
    Child rec;
    rec.name = "recorder";
    rec.argv = commonArgs("uvms-recorder");
    for (const char* a : {"--csv"}) rec.argv.push_back(a);
    rec.argv.push_back(shared ? vehicle_dir + "/run.csv" : cfg.out + "/run.csv");
    rec.argv.push_back("--ready-file");
    rec.argv.push_back(ready_file);
    if (cfg.recorder_duration_s > 0.0) {
      rec.argv.push_back("--duration");
      rec.argv.push_back(exactNumber(cfg.recorder_duration_s));
    }
    children.push_back(rec);
  }
  std::vector<double> delay(1, 0.0);
  for (const auto& s : serviceNames()) {
    Child c;
    c.name = s;
    c.argv = commonArgs("uvms-" + s);
    if (s == "plant") {
      // One reader per process and topic: fuzzy, mpc and recorder on uvms/plant/state;
      // reference, disturbance and supervisor on uvms/plant/progress. A process's readers
      // serve all its vehicles, and each vehicle's streams live in its own partition, so
      // other processes' vehicles never match.
      c.argv.push_back("--min-state-readers");
      c.argv.push_back("6");
      if (cfg.pace > 0.0) {  // the plant publishes the states, so it sets the pace
        c.argv.push_back("--pace");
        c.argv.push_back(exactNumber(cfg.pace));
      }
      if (fleet > 1) {  // let the other endpoint pairs match too
        c.argv.push_back("--settle-ms");
        c.argv.push_back("1000");
      }
    }
    double d = 0.0;
    for (const auto& l : cfg.late)
      if (l.service == s) d = l.seconds;
    children.push_back(c);
    delay.push_back(d);
  }
  for (auto& c : children) c.log = cfg.out + "/logs/" + c.name + ".log";
  std::vector<bool> restartable;
  try {
    for (const auto& c : children) restartable.push_back(restartPolicy(cfg, c.name));
  } catch (const std::invalid_argument& e) {
    spdlog::error("{}", e.what());
    return kUsage;
  }

  {
    // What killed processes of this domain left in /dev/shm (files whose lock no process
    // holds: never a live run's): Fast DDS would reuse such a port whose dead owner cannot
    // release its lock, so they go before anything starts.
    const auto removed = uvms::shm::removeLeftovers(static_cast<std::uint32_t>(domain));
    if (!removed.empty())
      spdlog::warn("removed {} file(s) of dead processes of domain {} from /dev/shm", removed.size(), domain);
  }
  const std::vector<std::string> shm_before = uvms::shm::runFiles();
  spdlog::info("run '{}': {} on domain {}, output {}", run_id, clock, domain, cfg.out);
  // A domain the launcher picked itself is written where uvmsctl looks first after --domain
  // and $UVMS_DDS_DOMAIN (docs/launch.md, "Which domain"); removed again when the run ends.
  struct CurrentRunGuard {
    bool written = false;
    ~CurrentRunGuard() {
      if (written) uvms::runtime::removeCurrentRun();
    }
  } current_run;
  if (cfg.domain < 0 && !uvms::runtime::domainFromEnvironment()) {
    current_run.written = uvms::runtime::writeCurrentRun(static_cast<std::uint32_t>(domain),
                                                         fs::absolute(cfg.out).string());
    if (current_run.written)
      spdlog::info("domain {} written to {}: uvmsctl in another terminal finds it there", domain,
                   uvms::runtime::currentRunFile());
    else
      spdlog::warn("cannot write {}: give uvmsctl --domain {}", uvms::runtime::currentRunFile(), domain);
  }

  bool failed = false, timed_out = false, interrupted = false, stopping = false, stalled = false;
  std::string failure;
  auto stopAll = [&](const std::string& why) {
    if (!stopping) spdlog::info("stopping every process ({})", why);
    stopping = true;
    for (auto& c : children) {
      if (c.running && !c.term_sent) {
        signalGroup(c, SIGTERM);
        c.term_sent = true;
        c.term_sent_at = Clock::now();
      }
    }
  };

  // --- start: the recorder first, its readers ready before any writer exists.
  if (std::string err = spawn(children[0], env); !err.empty()) {
    spdlog::error("cannot start uvms-recorder: {}", err);
    return kCannotStart;
  }
  const auto ready_deadline = Clock::now() + std::chrono::seconds(15);
  while (access(ready_file.c_str(), F_OK) != 0) {
    const int sig = waitSignal(std::chrono::milliseconds(20));
    if (sig == SIGINT || sig == SIGTERM) {
      interrupted = true;
      break;
    }
    if (reap(children[0]) || Clock::now() > ready_deadline) {
      failed = true;
      failure = "recorder not ready (" + describe(children[0]) + ")";
      break;
    }
  }
  std::vector<bool> started(children.size(), false);
  started[0] = true;
  const auto services_t0 = Clock::now();
  Clock::time_point others_started_at{};
  const std::string matched_file = ready_file + ".matched";
  if (failed || interrupted) stopAll(failed ? failure : "signal");

  // --- watch.
  const double total_s = scenario_json.value("duration", 0.0);
  // Shared hosting: the first vehicle's recording stands for the run's progress.
  const std::string progress_csv =
      shared ? cfg.out + "/vehicle-" + std::to_string(cfg.vehicle_id) + "/run.csv"
             : cfg.out + "/run.csv";
  Progress progress("run '" + run_id + "'", progress_csv, total_s,
                    cfg.fleet_size == 1 && progressWanted(cfg.progress), cfg.stall_s > 0.0);
  // --stall-timeout: the run has progressed when a process starts, the recorder has matched
  // every writer, or a new row is recorded; a start delayed on purpose (--late) is waiting,
  // not stalled.
  Clock::time_point last_progress = Clock::now();
  std::uint64_t rows_seen = 0;
  bool matched_seen = false;
  // The same bound as the services' own wait for their peers (ready_s above).
  const double match_wait_s = ready_s;
  // The Fast DDS segments this run's processes map: a segment's name carries no domain, and
  // another run's killed process may leave one meanwhile, which is not this run's leftover.
  std::set<std::string> our_segments;
  Clock::time_point next_maps{};
  for (;;) {
    const int sig = waitSignal(std::chrono::milliseconds(20));
    if ((sig == SIGINT || sig == SIGTERM) && !stopping) {
      interrupted = true;
      stopAll(std::string("launcher got ") + strsignal(sig));
    }
    const auto now = Clock::now();
    if (now >= next_maps) {
      for (const auto& c : children)
        if (c.pid > 0 && !c.exited) our_segments.merge(uvms::shm::segmentsMappedBy(c.pid));
      next_maps = now + std::chrono::seconds(1);
    }
    bool others_started = true;
    for (std::size_t i = 1; i + 1 < children.size(); ++i) others_started = others_started && started[i];
    if (others_started && others_started_at == Clock::time_point{}) others_started_at = now;
    for (std::size_t i = 1; i < children.size() && !stopping; ++i) {
      if (started[i] || secondsBetween(services_t0, now) < delay[i]) continue;
      if (i + 1 == children.size()) {
        // The plant starts the loop: only once the recorder matched every other writer
        // (a sample written more than a history before the match would never reach it).
        if (!others_started) continue;
        if (access(matched_file.c_str(), F_OK) != 0) {
          if (secondsBetween(others_started_at, now) < match_wait_s) continue;
          failed = true;
          failure = "the recorder did not match the services' writers within " +
                    std::to_string(static_cast<int>(match_wait_s)) + " s";
          stopAll(failure);
          continue;
        }
      }
      started[i] = true;
      last_progress = now;
      if (std::string err = spawn(children[i], env); !err.empty()) {
        failed = true;
        failure = "cannot start uvms-" + children[i].name + ": " + err;
        stopAll(failure);
      } else {
        spdlog::debug("started {} (pid {})", children[i].name, children[i].pid);
      }
    }
    bool all_done = true;
    for (std::size_t i = 0; i < children.size(); ++i) {
      Child& c = children[i];
      if (!started[i]) {
        if (stopping) continue;  // never started: nothing to wait for
        all_done = false;
        continue;
      }
      if (c.restart_pending) {
        all_done = false;
        if (stopping) {
          c.restart_pending = false;
        } else if (now >= c.restart_at) {
          c.restart_pending = false;
          c.exited = false;
          c.term_signal = 0;
          c.exit_code = -1;
          c.log = cfg.out + "/logs/" + c.name + "." + std::to_string(c.restarts) + ".log";
          last_progress = now;
          // The dead process's /dev/shm files stay until the run ends: its peers still map
          // its ports, and the new instance must not take its participant id (and ports).
          if (std::string err = spawn(c, env); !err.empty()) {
            failed = true;
            failure = "cannot restart uvms-" + c.name + ": " + err;
            stopAll(failure);
          } else {
            spdlog::warn("restarted {} (pid {}, restart {} of at most {}; log {})", c.name, c.pid, c.restarts,
                         kRestartsMax, c.log);
          }
        }
        continue;
      }
      if (!c.exited && reap(c)) {
        spdlog::log(c.ok() ? spdlog::level::debug : spdlog::level::warn, "{} ended: {}", c.name,
                    describe(c));
        // A crash (not a usage error, not a missing executable) of a restartable service in
        // a real-time run: started again after the back-off, the plant holding meanwhile.
        const bool crash = c.term_signal != 0 || (c.exit_code != kUsage && c.exit_code != kCannotStart);
        if (!c.ok() && !stopping && !failed && crash && clock == "realtime" && restartable[i] &&
            c.restarts < kRestartsMax) {
          const double backoff = std::min(kRestartMaxS, kRestartFirstS * std::pow(2.0, c.restarts));
          ++c.restarts;
          c.restart_pending = true;
          c.restart_at = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(backoff));
          spdlog::warn("{} ended with {}: restart {} of at most {} in {:.1f} s (see {})", c.name, describe(c),
                       c.restarts, kRestartsMax, backoff, c.log);
          all_done = false;
          continue;
        }
        if (!c.ok() && !failed) {
          failed = true;
          failure = c.name + " ended with " + describe(c) + " (see " + c.log + ")";
          stopAll(failure);
        }
      }
      if (!c.exited) all_done = false;
      if (!c.exited && c.term_sent && !c.kill_sent && secondsBetween(c.term_sent_at, now) > cfg.grace_s) {
        spdlog::warn("{} still running {:.1f} s after SIGTERM: SIGKILL", c.name, cfg.grace_s);
        signalGroup(c, SIGKILL);
        c.kill_sent = true;
      }
    }
    if (all_done) break;
    progress.poll(secondsBetween(t0, now));
    // Once the recorder has ended (realtime --record-duration) there are no rows to follow.
    if (!stopping && cfg.stall_s > 0.0 && !children[0].exited) {
      if (!matched_seen && access(matched_file.c_str(), F_OK) == 0) {
        matched_seen = true;
        last_progress = now;
      }
      if (progress.rows() != rows_seen) {
        rows_seen = progress.rows();
        last_progress = now;
      }
      for (std::size_t i = 1; i < children.size(); ++i)
        if (!started[i] && secondsBetween(services_t0, now) < delay[i]) last_progress = now;
      if (secondsBetween(last_progress, now) > cfg.stall_s) {
        stalled = true;
        failed = true;
        failure = fmt::format(
            "stalled: no new step recorded for {:g} s ({} rows so far; the services' logs say "
            "which input each step still waits for)",
            cfg.stall_s, rows_seen);
        stopAll(failure);
      }
    }
    const Child& plant = children.back();
    if (!stopping && plant.exited && children[0].exited) stopAll("plant and recorder finished");
    if (!stopping && cfg.timeout_s > 0.0 && secondsBetween(t0, now) > cfg.timeout_s) {
      timed_out = true;
      stopAll(fmt::format("timeout {:g} s", cfg.timeout_s));
    }
  }

  progress.finish(secondsBetween(t0, Clock::now()));

  // --- verify: nothing left in /dev/shm by this run; after a killed process, remove what
  // it left (only files whose lock nobody holds: never another live run's).
  bool died_by_signal = false;
  for (const auto& c : children)
    died_by_signal = died_by_signal || c.term_signal != 0 || c.kill_sent || c.restarts > 0;
  std::vector<std::string> shm_removed;
  if (died_by_signal && cfg.fleet_size == 1) {
    shm_removed = uvms::shm::removeLeftovers(static_cast<std::uint32_t>(domain));
    if (!shm_removed.empty())
      spdlog::warn("removed {} file(s) a killed process left in /dev/shm", shm_removed.size());
  }
  const std::vector<std::string> shm_after = uvms::shm::runFiles();
  std::vector<std::string> shm_new;
  std::set_difference(shm_after.begin(), shm_after.end(), shm_before.begin(), shm_before.end(),
                      std::back_inserter(shm_new));
  // In a fleet the other vehicles' processes come and go in the same /dev/shm: the fleet's
  // launcher checks once every vehicle is done.
  const std::vector<std::string> shm_left =
      cfg.fleet_size > 1 ? std::vector<std::string>{}
                         : uvms::shm::attributable(uvms::shm::leftByDeadProcesses(uvms::shm::ofDomain(
                                                       shm_new, static_cast<std::uint32_t>(domain))),
                                                   our_segments);

  bool killed = false;
  for (const auto& c : children) killed = killed || c.kill_sent;
  int code = kOk;
  if (timed_out) code = kTimeout;
  else if (stalled) code = kStalled;
  else if (failed || killed) code = kServiceFailed;
  else if (!shm_left.empty()) code = kShmLeftover;

  json report;
  report["run_id"] = run_id;
  report["domain"] = domain;
  report["clock"] = clock;
  report["pace"] = cfg.pace;
  report["vehicles"] = cfg.vehicles;
  report["first_vehicle_id"] = cfg.vehicle_id;
  report["hosting"] = shared ? "shared" : "per-vehicle";
  report["scenario"] = cfg.scenario;
  report["mode_plan"] = scenario_json.value("mode_plan", json::array());
  report["out"] = cfg.out;
  {
    const char* inherited = std::getenv("UVMS_DDS_SECURITY_DIR");
    report["security"] = !security_dir.empty() ? security_dir
                         : (inherited != nullptr ? std::string(inherited) : std::string());
  }
  report["interrupted"] = interrupted;
  report["timed_out"] = timed_out;
  report["stalled"] = stalled;
  report["failure"] = failure;
  report["exit_code"] = code;
  report["wall_seconds"] = secondsBetween(t0, Clock::now());
  json kids = json::array();
  for (std::size_t i = 0; i < children.size(); ++i) {
    const Child& c = children[i];
    json k = {{"name", c.name},
              {"pid", c.pid},
              {"started", started[i] && c.pid > 0},
              {"delay_s", delay[i]},
              {"result", describe(c)},
              {"exit_code", c.exit_code},
              {"signal", c.term_signal},
              {"sigterm_sent", c.term_sent},
              {"sigkill_sent", c.kill_sent},
              {"restarts", c.restarts},
              {"restart_policy", restartable[i] && clock == "realtime" ? "restart" : "stop"},
              {"log", c.log}};
    if (c.pid > 0) {
      k["started_s"] = secondsBetween(t0, c.started);
      if (c.exited) k["ended_s"] = secondsBetween(t0, c.ended);
      if (c.exited && c.term_sent) k["stop_latency_s"] = secondsBetween(c.term_sent_at, c.ended);
      if (c.exited) {
        k["max_rss_kb"] = c.max_rss_kb;
        k["cpu_s"] = c.cpu_user_s + c.cpu_sys_s;
      }
    }
    kids.push_back(k);
  }
  report["processes"] = kids;
  int restarts = 0;
  for (const auto& c : children) restarts += c.restarts;
  report["restarts"] = restarts;
  report["shm"] = {{"new", shm_new}, {"left_behind", shm_left}, {"removed_after_kill", shm_removed}};
  try {
    uvms::io::writeFileAtomic(cfg.out + "/launch.json", report.dump(2) + "\n");
  } catch (const std::exception& e) {
    spdlog::error("cannot write launch.json: {}", e.what());
  }
  for (const auto& c : children)
    if (c.kill_sent) spdlog::warn("straggler: {} (pid {}) needed SIGKILL", c.name, c.pid);
  for (const auto& s : shm_left) spdlog::warn("left behind in /dev/shm: {}", s);
  if (!failure.empty()) spdlog::error("{}", failure);
  spdlog::info("run '{}' {} in {:.1f} s (exit {})", run_id,
               code == kOk ? (interrupted ? "stopped on signal" : "done") : "FAILED",
               report["wall_seconds"].get<double>(), code);
  if (report_out != nullptr) *report_out = report;
  if (interrupted && code == kOk) return kOk;
  return code;
}

}  // namespace

int runDistributed(const RunConfig& cfg, json* report_out) {
  if (cfg.retries > 0 || cfg.pace > 0.0) {
    json scenario_json = json::object();
    try {
      scenario_json = readJson(cfg.scenario);
    } catch (const std::exception&) {
      // runOnce reports the unreadable scenario
    }
    if (runClock(cfg, scenario_json) == "realtime") {
      // A realtime run depends on timing: a second attempt is another experiment, not the
      // same run, so only lockstep runs are retried. A realtime run is paced by --rate-hz.
      if (cfg.retries > 0)
        spdlog::error("--retries: only for lockstep runs (a realtime attempt is a different "
                      "run); got clock realtime");
      else
        spdlog::error("--pace: only for lockstep runs (a realtime run keeps --rate-hz); got "
                      "clock realtime");
      return kUsage;
    }
  }
  if (cfg.retries <= 0) return runOnce(cfg, report_out);
  json attempts = json::array();
  for (int attempt = 1;; ++attempt) {
    json report = json::object();  // stays empty when the attempt ends before it starts
    const int code = runOnce(cfg, &report);
    const std::string failure = report.value("failure", std::string());
    attempts.push_back({{"attempt", attempt},
                        {"exit_code", code},
                        {"failure", failure},
                        {"wall_seconds", report.value("wall_seconds", 0.0)}});
    const bool retry = (code == kStalled || code == kServiceFailed) &&
                       !report.value("interrupted", false) && attempt <= cfg.retries;
    if (!retry) {
      report["attempts"] = attempts;
      if (fs::exists(cfg.out + "/launch.json")) {
        try {
          uvms::io::writeFileAtomic(cfg.out + "/launch.json", report.dump(2) + "\n");
        } catch (const std::exception& e) {
          spdlog::error("cannot write launch.json: {}", e.what());
        }
      }
      if (attempt > 1)
        spdlog::log(code == kOk ? spdlog::level::info : spdlog::level::err,
                    "{} after {} attempt(s); the failed ones are kept in {}/attempt-*",
                    code == kOk ? "done" : "FAILED", attempt, cfg.out);
      if (report_out != nullptr) *report_out = report;
      return code;
    }
    // Keep what the failed attempt wrote, out of the next attempt's way.
    const fs::path keep = fs::path(cfg.out) / ("attempt-" + std::to_string(attempt));
    std::error_code ec;
    fs::remove_all(keep, ec);
    fs::create_directories(keep, ec);
    std::vector<std::string> names = {"logs", "stats", "launch.json", "run.csv", "run.csv.tmp"};
    for (int i = 0; cfg.vehicles > 1 && i < cfg.vehicles; ++i)  // shared hosting
      names.push_back("vehicle-" + std::to_string(cfg.vehicle_id + static_cast<std::uint32_t>(i)));
    for (const auto& name : names) {
      if (ec) break;  // each call clears ec on success: stop at the first failure
      if (fs::exists(fs::path(cfg.out) / name)) fs::rename(fs::path(cfg.out) / name, keep / name, ec);
    }
    if (ec) {
      spdlog::error("cannot keep attempt {} in {}: {}", attempt, keep.string(), ec.message());
      if (report_out != nullptr) *report_out = report;
      return code;
    }
    spdlog::warn("attempt {} of {} failed (exit {}: {}); its files are in {}; starting the "
                 "whole run again",
                 attempt, cfg.retries + 1, code, failure, keep.string());
  }
}

}  // namespace uvms::launch
