// uvmsctl status [--json] [--watch [S]] [--timeout S] [--vehicle-id N]: the latest
// SupervisorStatus and HealthStatus (both transient-local, so a tool started late still sees
// them) and the newest PlantState (whether the plant holds). At most 100 columns: a headline
// (mode, time, holding or health), the tracking error, one row per service, and loop
// statistics only for the services that publish them. --watch redraws in place like top.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/conversions/conversions.hpp>
#include <uvms/runtime/signals.hpp>
#include <uvms/runtime/topics.hpp>

#include "sample_json.hpp"
#include "uvmsctl.hpp"

namespace uvms::ctl {

namespace {

constexpr std::size_t kColumns = 100;

struct StatusArgs {
  bool json = false;
  std::string watch;  // "" = once; otherwise the refresh period [s]
  CLI::Option* watch_option = nullptr;
  std::string timeout, vehicle_id;
};

/// What one screen shows.
struct Snapshot {
  ::uvms::SupervisorStatus status;
  ::uvms::HealthStatus health;
  ::uvms::PlantState state;
  bool have_health = false, have_state = false;
};

/// Whether the plant is in its fail-safe hold: the newest state says so, or its heartbeat
/// reports the fault state it keeps while holding.
bool holding(const Snapshot& s) {
  if (s.have_state && s.state.held()) return true;
  if (!s.have_health) return false;
  for (std::size_t i = 0; i < s.health.service().size(); ++i)
    if (std::string(s.health.service()[i].c_str()) == "plant" && s.health.state()[i] == ::uvms::SERVICE_FAULT)
      return true;
  return false;
}

std::string fit(std::string line) {
  if (line.size() > kColumns) line.resize(kColumns);
  return line;
}

template <class... A>
std::string format(const char* fmt, A... a) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, a...);
  return buf;
}

std::vector<std::string> screen(const Snapshot& s) {
  std::vector<std::string> lines;
  const auto& st = s.status;
  const bool hold = holding(s);
  std::string head = format("%s  t %.3f s  step %llu  weight %.3g  switches %u",
                            conversions::toString(st.mode()), st.t(),
                            static_cast<unsigned long long>(st.step()), st.weight(), st.switch_count());
  if (hold) {
    head += "  HOLDING: plant fail-safe hold (no fresh command)";
  } else if (!s.have_health) {
    head += "  health: none published";
  } else {
    const double age = ageSeconds(s.health.wall_time_ns());
    if (age > 2.0)
      head += format("  STALE: supervisor silent %.1f s", age);
    else if (!s.health.all_alive())
      head += "  DEGRADED: a service is silent or stuck";
    else
      head += "  ok: all alive and progressing";
  }
  lines.push_back(head);
  lines.push_back(format("  last switch: %s -> %s at step %llu (blend %u steps): %s",
                         conversions::toString(st.previous_mode()), conversions::toString(st.mode()),
                         static_cast<unsigned long long>(st.switch_step()), st.blend_steps(),
                         st.reason().c_str()));
  if (!s.have_health) return lines;
  const auto& h = s.health;
  const auto& e = h.tracking_error();
  const auto& m = h.tracking_error_max();
  lines.push_back(format("  |q - q_ref|  X %.3g m  Z %.3g m  pitch %.3g rad  link %.3g rad", e[0], e[1], e[2], e[3]));
  lines.push_back(format("  max          X %.3g m  Z %.3g m  pitch %.3g rad  link %.3g rad", m[0], m[1], m[2], m[3]));
  lines.push_back(format("  %-12s %-5s %-8s %-8s %10s %8s  %s", "service", "alive", "progress", "state", "step",
                         "silent_s", "detail"));
  const auto state_json = toJson(h).at("services");
  for (std::size_t i = 0; i < h.service().size(); ++i)
    lines.push_back(format("  %-12s %-5s %-8s %-8s %10llu %8.2f  %s", h.service()[i].c_str(),
                           h.alive()[i] ? "yes" : "NO", h.progressing()[i] ? "yes" : "NO",
                           state_json[i].at("state").get<std::string>().c_str(),
                           static_cast<unsigned long long>(h.service_step()[i]), h.silent_s()[i],
                           h.detail()[i].c_str()));
  // Loop statistics: only services that publish them (LoopStats.steps > 0).
  bool any = false;
  for (std::size_t i = 0; i < h.service().size(); ++i) {
    if (h.loop_steps()[i] == 0) continue;
    if (!any)
      lines.push_back(format("  %-12s %12s %10s %10s %10s %10s %10s", "loop", "steps", "late", "missing", "dl_miss",
                             "p99_us", "rejected"));
    any = true;
    lines.push_back(format("  %-12s %12llu %10llu %10llu %10llu %10.0f %10llu", h.service()[i].c_str(),
                           static_cast<unsigned long long>(h.loop_steps()[i]),
                           static_cast<unsigned long long>(h.late()[i]),
                           static_cast<unsigned long long>(h.missing()[i]),
                           static_cast<unsigned long long>(h.deadline_misses()[i]), h.latency_p99_us()[i],
                           static_cast<unsigned long long>(i < h.rejected().size() ? h.rejected()[i] : 0)));
  }
  for (auto& l : lines) l = fit(l);
  return lines;
}

nlohmann::json snapshotJson(const Snapshot& s) {
  nlohmann::json j = toJson(s.status);
  j["holding"] = holding(s);
  j["health"] = s.have_health ? toJson(s.health) : nlohmann::json(nullptr);
  return j;
}

runtime::BoundedExit runStatus(const Global& g, const StatusArgs& a) {
  const double timeout = timeoutOf(a.timeout);
  const std::uint32_t vehicle = vehicleOf(a.vehicle_id);
  const double period = a.watch_option->count() == 0 ? 0.0 : a.watch.empty() ? 1.0
                                       : runtime::parseNumber("--watch", a.watch, 0.1, 3600.0);
  using namespace std::chrono;
  const auto deadline = steady_clock::now() + duration_cast<steady_clock::duration>(duration<double>(timeout));
  runtime::Waker waker;
  runtime::SignalWatcher signals([&waker] { waker.requestStop(); });  // Ctrl-C ends --watch
  auto participant = makeParticipant(g, "status");
  runtime::Reader<::uvms::SupervisorStatus> reader(*participant, runtime::kSupervisorStatusTopic, {0, &waker, 8});
  runtime::Reader<::uvms::HealthStatus> health_reader(*participant, runtime::kHealthStatusTopic, {0, &waker, 8});
  // No waker: 1 kHz states only need to be looked at when the screen is drawn.
  runtime::Reader<::uvms::PlantState> states(*participant, runtime::kPlantStateTopic, {0, nullptr, 8});
  Snapshot snap;
  // Both are transient-local and come with discovery; the health is optional (printed as
  // missing) so an older supervisor still answers.
  auto both = [&] { return reader.latest(vehicle, snap.status) && health_reader.latest(vehicle, snap.health); };
  while (!both() && !waker.stopRequested()) {
    const auto now = steady_clock::now();
    if (now >= deadline) break;
    waker.waitFor(std::min(duration_cast<nanoseconds>(deadline - now), nanoseconds(100ms)), both);
  }
  if (!reader.latest(vehicle, snap.status)) return noAnswer(g, "supervisor", timeout);
  const bool tty = ::isatty(1) == 1;
  for (bool first = true;; first = false) {
    reader.latest(vehicle, snap.status);
    snap.have_health = health_reader.latest(vehicle, snap.health);
    snap.have_state = states.latest(vehicle, snap.state);
    if (a.json) {
      std::printf("%s\n", snapshotJson(snap).dump().c_str());
    } else {
      // In place: cursor home, draw, clear what an older, longer screen left below.
      if (period > 0.0 && tty) std::printf(first ? "\033[H\033[2J" : "\033[H");
      for (const auto& l : screen(snap)) std::printf("%s%s\n", l.c_str(), period > 0.0 && tty ? "\033[K" : "");
      if (period > 0.0 && tty) std::printf("\033[J");
      else if (period > 0.0) std::printf("\n");
    }
    std::fflush(stdout);
    if (period <= 0.0) return kOk;
    waker.waitFor(duration_cast<nanoseconds>(duration<double>(period)), [] { return false; });
    if (waker.stopRequested()) return kOk;
  }
}

}  // namespace

Command addStatusCommand(CLI::App& app) {
  auto args = std::make_shared<StatusArgs>();
  CLI::App* sub = app.add_subcommand("status", "mode, time, hold and health of every service (--watch: live)");
  sub->add_flag("--json", args->json, "one JSON object (per refresh with --watch)");
  args->watch_option =
      sub->add_option("--watch", args->watch, "redraw in place every S seconds (default 1) until Ctrl-C")
          ->expected(0, 1)
          ->type_name("[S]");
  addTimeout(sub, args->timeout);
  addVehicle(sub, args->vehicle_id);
  return Command{sub, [args](const Global& g) { return runStatus(g, *args); }};
}

}  // namespace uvms::ctl
