#include "vehicles.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <filesystem>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include <uvms/runtime/parse.hpp>

#include <uvms/app/io.hpp>

#include <uvms/runtime/shm.hpp>

#include "process.hpp"

namespace uvms::launch {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double secondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The argv of one group's `uvms-launch run`: everything of config, for `count` vehicles
// from id (one: an ordinary run; more: a shared-hosting run of them).
std::vector<std::string> vehicleArgs(const RunConfig& cfg, const std::string& self,
                                     std::uint32_t id, int count, const std::string& out,
                                     int domain, const std::string& run_id) {
  std::vector<std::string> a = {self,          "run",
                                "--scenario",  cfg.scenario,
                                "--out",       out,
                                "--vehicle-id", std::to_string(id),
                                "--domain",    std::to_string(domain),
                                "--fleet-size", std::to_string(cfg.vehicles),
                                "--run-id",    run_id,
                                "--grace",     exactNumber(cfg.grace_s),
                                "--rate-hz",   exactNumber(cfg.rate_hz)};
  auto opt = [&](const char* name, const std::string& v) {
    if (!v.empty()) {
      a.push_back(name);
      a.push_back(v);
    }
  };
  if (count > 1) {
    opt("--vehicles", std::to_string(count));
    opt("--hosting", "shared");
  }
  opt("--clock", cfg.clock);
  opt("--mode-plan", cfg.mode_plan);
  opt("--qos", cfg.qos);
  opt("--log-level", cfg.log_level);
  opt("--bin-dir", cfg.bin_dir);
  opt("--cpu-affinity", cfg.cpu_affinity);
  if (cfg.rt_priority > 0) opt("--rt-priority", std::to_string(cfg.rt_priority));
  if (cfg.offpath_nice > 0) opt("--offpath-nice", std::to_string(cfg.offpath_nice));
  if (cfg.timeout_s > 0.0) opt("--timeout", exactNumber(cfg.timeout_s));
  if (cfg.stall_s > 0.0) opt("--stall-timeout", exactNumber(cfg.stall_s));
  if (cfg.retries > 0) opt("--retries", std::to_string(cfg.retries));
  if (cfg.pace > 0.0) opt("--pace", exactNumber(cfg.pace));
  if (cfg.recorder_duration_s > 0.0) opt("--record-duration", exactNumber(cfg.recorder_duration_s));
  for (const auto& l : cfg.late) opt("--late", l.service + ":" + exactNumber(l.seconds));
  return a;
}

}  // namespace

int runVehicles(const RunConfig& cfg) {
  const auto t0 = Clock::now();
  int domain = 0;
  try {
    domain = runDomain(cfg.domain);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kUsage;
  }
  std::error_code ec;
  fs::create_directories(cfg.out, ec);
  if (ec) {
    spdlog::error("cannot create {}: {}", cfg.out, ec.message());
    return kCannotStart;
  }
  const std::string self = selfDir() + "/uvms-launch";
  const std::string run_id = cfg.run_id.empty()
                                 ? fs::path(cfg.out).filename().string() + "-" + std::to_string(getpid())
                                 : cfg.run_id;
  // Per-vehicle hosting: groups of one; shared with --vehicles-per-process K: groups of K.
  const int group = cfg.hosting == "shared" && cfg.vehicles_per_process > 0
                        ? std::min(cfg.vehicles_per_process, cfg.vehicles)
                        : 1;
  std::vector<Child> runs;
  std::vector<int> counts;
  for (int i = 0; i < cfg.vehicles; i += group) {
    const std::uint32_t id = cfg.vehicle_id + static_cast<std::uint32_t>(i);
    const int count = std::min(group, cfg.vehicles - i);
    Child c;
    c.name = count == 1 ? "vehicle-" + std::to_string(id)
                        : "vehicles-" + std::to_string(id) + "-" +
                              std::to_string(id + static_cast<std::uint32_t>(count) - 1);
    const std::string out = cfg.out + "/" + c.name;
    c.argv = vehicleArgs(cfg, self, id, count, out, domain, run_id + "-v" + std::to_string(id));
    c.log = cfg.out + "/" + c.name + ".log";
    runs.push_back(c);
    counts.push_back(count);
  }
  spdlog::info("run '{}': {} vehicles (ids {}..{}) on domain {}, {} per set of processes, "
               "output {}",
               run_id, cfg.vehicles, cfg.vehicle_id,
               cfg.vehicle_id + static_cast<std::uint32_t>(cfg.vehicles) - 1, domain, group,
               cfg.out);

  const std::vector<std::string> shm_before = uvms::shm::runFiles();
  bool interrupted = false, stopping = false;
  // A vehicle's launcher stops its own services within its grace; allow it that and more.
  const double parent_grace = 3.0 * cfg.grace_s + 10.0;
  auto stopAll = [&](const std::string& why) {
    if (!stopping) spdlog::info("stopping every vehicle ({})", why);
    stopping = true;
    for (auto& c : runs) {
      if (c.running && !c.term_sent) {
        signalGroup(c, SIGTERM);
        c.term_sent = true;
        c.term_sent_at = Clock::now();
      }
    }
  };
  for (auto& c : runs) {
    if (std::string err = spawn(c, {}); !err.empty()) {
      spdlog::error("cannot start {}: {}", c.name, err);
      stopAll("start failure");
      break;
    }
  }
  for (;;) {
    const int sig = waitSignal(std::chrono::milliseconds(50));
    if ((sig == SIGINT || sig == SIGTERM) && !stopping) {
      interrupted = true;
      stopAll(std::string("launcher got ") + strsignal(sig));
    }
    bool all_done = true;
    const auto now = Clock::now();
    for (auto& c : runs) {
      if (c.pid <= 0) continue;
      if (!c.exited && reap(c))
        spdlog::log(c.ok() ? spdlog::level::info : spdlog::level::warn, "{} ended: {}", c.name,
                    describe(c));
      if (!c.exited) all_done = false;
      if (!c.exited && c.term_sent && !c.kill_sent && secondsBetween(c.term_sent_at, now) > parent_grace) {
        spdlog::warn("{} still running {:.0f} s after SIGTERM: SIGKILL", c.name, parent_grace);
        signalGroup(c, SIGKILL);
        c.kill_sent = true;
      }
    }
    if (all_done) break;
  }

  int code = kOk;
  json vehicles = json::array();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Child& c = runs[i];
    int vc = c.pid <= 0 ? kCannotStart : (c.exited && c.term_signal == 0 ? c.exit_code : kServiceFailed);
    if (code == kOk && vc != kOk) code = vc;
    json v = {{"vehicle_id", cfg.vehicle_id + static_cast<std::uint32_t>(i) * static_cast<std::uint32_t>(group)},
              {"vehicles", counts[i]},
              {"out", cfg.out + "/" + c.name},
              {"log", c.log},
              {"result", describe(c)},
              {"exit_code", vc}};
    if (c.pid > 0 && c.exited) v["wall_seconds"] = secondsBetween(c.started, c.ended);
    vehicles.push_back(v);
  }
  // Fast DDS SHM files that appeared during the fleet's run and no live process holds.
  const std::vector<std::string> shm_after = uvms::shm::runFiles();
  std::vector<std::string> shm_new;
  std::set_difference(shm_after.begin(), shm_after.end(), shm_before.begin(), shm_before.end(),
                      std::back_inserter(shm_new));
  const std::vector<std::string> shm_left =
      uvms::shm::leftByDeadProcesses(uvms::shm::ofDomain(shm_new, static_cast<std::uint32_t>(domain)));
  for (const auto& s : shm_left) spdlog::warn("left behind in /dev/shm: {}", s);
  if (code == kOk && !shm_left.empty()) code = kShmLeftover;
  json report = {{"run_id", run_id},
                 {"domain", domain},
                 {"vehicles", cfg.vehicles},
                 {"first_vehicle_id", cfg.vehicle_id},
                 {"hosting", cfg.hosting},
                 {"vehicles_per_process", group},
                 {"interrupted", interrupted},
                 {"exit_code", code},
                 {"wall_seconds", secondsBetween(t0, Clock::now())},
                 {"runs", vehicles},
                 {"shm", {{"new", shm_new}, {"left_behind", shm_left}}}};
  try {
    uvms::io::writeFileAtomic(cfg.out + "/launch.json", report.dump(2) + "\n");
  } catch (const std::exception& e) {
    spdlog::error("cannot write launch.json: {}", e.what());
  }
  spdlog::info("run '{}': {} vehicles {} in {:.1f} s (exit {})", run_id, cfg.vehicles,
               code == kOk ? "done" : "FAILED", report["wall_seconds"].get<double>(), code);
  if (interrupted && code == kOk) return kOk;
  return code;
}

}  // namespace uvms::launch
