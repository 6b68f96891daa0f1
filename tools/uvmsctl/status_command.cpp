// uvmsctl status [--json] [--timeout S] [--vehicle-id N]: the latest SupervisorStatus and
// HealthStatus (both transient-local, so a tool started late still sees them): mode, sim
// time, each service alive or not, tracking errors, loop statistics.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>

#include <nlohmann/json.hpp>

#include <uvms/conversions/conversions.hpp>
#include <uvms/runtime/topics.hpp>

#include "uvmsctl.hpp"

namespace uvms::ctl {

namespace {

struct StatusArgs {
  bool json = false;
  double timeout = 3.0;
  std::uint32_t vehicle_id = 0;
};

nlohmann::json toJson(const ::uvms::SupervisorStatus& s) {
  return nlohmann::json{{"vehicle_id", s.vehicle_id()},
                        {"mode", conversions::toString(s.mode())},
                        {"previous_mode", conversions::toString(s.previous_mode())},
                        {"step", s.step()},
                        {"t", s.t()},
                        {"weight", s.weight()},
                        {"switch_count", s.switch_count()},
                        {"switch_step", s.switch_step()},
                        {"blend_steps", s.blend_steps()},
                        {"blend_from", s.blend_from()},
                        {"blend_to", s.blend_to()},
                        {"valid_through_step", s.valid_through_step()},
                        {"reason", std::string(s.reason().c_str())}};
}

const char* stateName(::uvms::ServiceState s) {
  switch (s) {
    case ::uvms::SERVICE_STARTING: return "starting";
    case ::uvms::SERVICE_RUNNING: return "running";
    case ::uvms::SERVICE_STOPPING: return "stopping";
    case ::uvms::SERVICE_FAULT: return "fault";
  }
  return "?";
}

double ageSeconds(std::uint64_t wall_ns) {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  const double now = static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
  return now - static_cast<double>(wall_ns) * 1e-9;
}

const char* stateName(std::uint32_t s) {
  return s <= static_cast<std::uint32_t>(::uvms::SERVICE_FAULT)
             ? stateName(static_cast<::uvms::ServiceState>(s))
             : "?";
}

nlohmann::json toJson(const ::uvms::HealthStatus& h) {
  nlohmann::json services = nlohmann::json::array();
  for (std::size_t i = 0; i < h.service().size(); ++i)
    services.push_back({{"service", std::string(h.service()[i].c_str())},
                        {"alive", static_cast<bool>(h.alive()[i])},
                        {"progressing", static_cast<bool>(h.progressing()[i])},
                        {"state", stateName(h.state()[i])},
                        {"step", h.service_step()[i]},
                        {"silent_s", h.silent_s()[i]},
                        {"losses", h.losses()[i]},
                        {"loop_steps", h.loop_steps()[i]},
                        {"late", h.late()[i]},
                        {"missing", h.missing()[i]},
                        {"deadline_misses", h.deadline_misses()[i]},
                        {"latency_p99_us", h.latency_p99_us()[i]},
                        {"detail", std::string(h.detail()[i].c_str())}});
  return nlohmann::json{{"seq", h.seq()},
                        {"age_s", ageSeconds(h.wall_time_ns())},
                        {"mode", conversions::toString(h.mode())},
                        {"step", h.step()},
                        {"t", h.t()},
                        {"all_alive", h.all_alive()},
                        {"tracking_error", h.tracking_error()},
                        {"tracking_error_max", h.tracking_error_max()},
                        {"services", services}};
}

void printHealth(const ::uvms::HealthStatus& h) {
  const double age = ageSeconds(h.wall_time_ns());
  std::printf("health %s at step %llu, t %.6g s (%.1f s ago%s)\n",
              h.all_alive() ? "ok: every service alive and progressing" : "DEGRADED",
              static_cast<unsigned long long>(h.step()), h.t(), age,
              age > 2.0 ? ": the supervisor itself is silent" : "");
  std::printf("  %-12s %-5s %-8s %-8s %10s %8s %8s %8s %8s %10s  %s\n", "service", "alive",
              "progress", "state", "step", "silent_s", "late", "missing", "dl_miss", "p99_us",
              "detail");
  for (std::size_t i = 0; i < h.service().size(); ++i)
    std::printf("  %-12s %-5s %-8s %-8s %10llu %8.2f %8llu %8llu %8llu %10.0f  %s\n",
                h.service()[i].c_str(), h.alive()[i] ? "yes" : "NO",
                h.progressing()[i] ? "yes" : "NO", stateName(h.state()[i]),
                static_cast<unsigned long long>(h.service_step()[i]), h.silent_s()[i],
                static_cast<unsigned long long>(h.late()[i]),
                static_cast<unsigned long long>(h.missing()[i]),
                static_cast<unsigned long long>(h.deadline_misses()[i]), h.latency_p99_us()[i],
                h.detail()[i].c_str());
  const auto& e = h.tracking_error();
  const auto& m = h.tracking_error_max();
  std::printf("  tracking |q - q_ref|: X %.4g m, Z %.4g m, pitch %.4g rad, link %.4g rad "
              "(max X %.4g, Z %.4g, pitch %.4g, link %.4g)\n",
              e[0], e[1], e[2], e[3], m[0], m[1], m[2], m[3]);
}

int runStatus(const Global& g, const StatusArgs& a) {
  try {
    checkTimeout(a.timeout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvmsctl status: %s\n", e.what());
    return kUsage;
  }
  using namespace std::chrono;
  const auto deadline = steady_clock::now() + duration_cast<steady_clock::duration>(duration<double>(a.timeout));
  auto participant = makeParticipant(g, "status");
  runtime::Waker waker;
  runtime::Reader<::uvms::SupervisorStatus> reader(*participant, runtime::kSupervisorStatusTopic,
                                               {0, &waker, 8});
  runtime::Reader<::uvms::HealthStatus> health_reader(*participant, runtime::kHealthStatusTopic,
                                                  {0, &waker, 8});
  ::uvms::SupervisorStatus s;
  ::uvms::HealthStatus h;
  // Both are transient-local and come with discovery; the health is optional (printed as
  // missing) so an older supervisor still answers.
  auto both = [&] { return reader.latest(a.vehicle_id, s) && health_reader.latest(a.vehicle_id, h); };
  while (!both()) {
    const auto now = steady_clock::now();
    if (now >= deadline) break;
    waker.waitFor(std::min(duration_cast<nanoseconds>(deadline - now), nanoseconds(100ms)), both);
  }
  if (!reader.latest(a.vehicle_id, s)) {
    std::printf("no supervisor status within %g s\n", a.timeout);
    return kNoAnswer;
  }
  const bool have_health = health_reader.latest(a.vehicle_id, h);
  if (a.json) {
    nlohmann::json j = toJson(s);
    j["health"] = have_health ? toJson(h) : nlohmann::json(nullptr);
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("mode %s (from %s at step %llu, blend %u steps), step %llu, t %.6g s, weight %.6g, "
                "switches %u, valid through step %llu, reason: %s\n",
                conversions::toString(s.mode()), conversions::toString(s.previous_mode()),
                static_cast<unsigned long long>(s.switch_step()), s.blend_steps(),
                static_cast<unsigned long long>(s.step()), s.t(), s.weight(), s.switch_count(),
                static_cast<unsigned long long>(s.valid_through_step()), s.reason().c_str());
    if (have_health)
      printHealth(h);
    else
      std::printf("health: none published (supervisor without health monitor)\n");
  }
  return kOk;
}

}  // namespace

Command addStatusCommand(CLI::App& app) {
  auto args = std::make_shared<StatusArgs>();
  CLI::App* sub = app.add_subcommand("status", "print the supervisor's latest status and the health of every service");
  sub->add_flag("--json", args->json, "one JSON object");
  sub->add_option("--timeout", args->timeout, "seconds to wait for a status (default 3)");
  sub->add_option("--vehicle-id", args->vehicle_id, "vehicle (default 0)");
  return Command{sub, [args](const Global& g) { return runStatus(g, *args); }};
}

}  // namespace uvms::ctl
