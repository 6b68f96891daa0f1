// uvms_reliability_hostile: a hostile publisher for the reliability tests. Inside vehicle
// <id>'s partitions it sends, on every input topic of the loop (PlantState, PlantProgress,
// Reference, Compensation, ActuatorCommand, DisturbanceApplied, SupervisorStatus), --per-kind samples
// of every kind of bad input, one of each per round, aimed at the newest state step j it
// sees:
//   nan, inf   a non-finite field, for steps j..j+2 (where the real samples are due)
//   range      a finite value outside the type's physical range (a 1e12 m position, a weight
//              of 7, a 1e12 N estimate), for steps j..j+2
//   enum       a mode that does not exist (commands, statuses)
//   vehicle    a valid-looking sample for another vehicle
//   max_step   a valid-looking sample for step 2^64-1
//   future     a valid-looking sample for step j + 5000
//   stale      a valid-looking sample for step j - 300
// A finite command or force of any size is valid (the plant saturates it), and a finite
// in-range sample for a pending step is indistinguishable from the real one without DDS
// Security: neither is sent. Writes {"guid_prefix", "sent": {topic: {kind: n}}} to --report.
#include <array>
#include <chrono>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/signals.hpp>

namespace {
using namespace std::chrono_literals;
namespace d = uvms::runtime;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint64_t kMaxStep = std::numeric_limits<std::uint64_t>::max();
const char* const kKinds[] = {"nan", "inf", "range", "enum", "vehicle", "max_step", "future", "stale"};

using Counts = std::map<std::string, std::map<std::string, std::uint64_t>>;

// A valid-looking sample of each type for vehicle v, step k: bad only in `kind`.
struct Forge {
  std::uint32_t vehicle;
  double dt;
  // Returns false when the kind does not apply to the type.
  static double bad(const std::string& kind) { return kind == "nan" ? kNan : kind == "inf" ? kInf : 1e12; }
  static bool fieldKind(const std::string& kind) { return kind == "nan" || kind == "inf" || kind == "range"; }

  bool state(const std::string& kind, std::uint64_t k, uvms::PlantState& s) const {
    if (kind == "enum") return false;
    s = uvms::PlantState();
    s.vehicle_id(vehicle);
    s.step(k);
    s.t(static_cast<double>(k) * dt);
    s.q({0.5, -0.5, 0.2, 0.3});
    s.qd({0.1, 0.1, 0.0, 0.0});
    if (fieldKind(kind)) s.q({bad(kind), 0.0, 0.0, 0.0});
    return true;
  }
  bool reference(const std::string& kind, std::uint64_t k, uvms::Reference& r) const {
    if (kind == "enum") return false;
    r = uvms::Reference();
    r.vehicle_id(vehicle);
    r.step(k);
    r.t(static_cast<double>(k) * dt);
    r.q({0.5, -0.5, 0.2, 0.3});
    if (fieldKind(kind)) r.qd({0.0, bad(kind), 0.0, 0.0});
    return true;
  }
  bool compensation(const std::string& kind, std::uint64_t k, uvms::Compensation& c) const {
    c = uvms::Compensation();
    c.vehicle_id(vehicle);
    c.step(k);
    c.t(static_cast<double>(k) * dt);
    c.delta_est({300.0, -300.0, 100.0, 100.0});
    c.total({300.0, -300.0, 100.0, 100.0});
    c.weight(1.0);
    if (fieldKind(kind)) c.total({bad(kind), 0.0, 0.0, 0.0});
    if (kind == "enum") c.weight(7.0);  // no mode has this weight
    return true;
  }
  bool command(const std::string& kind, std::uint64_t k, uvms::ActuatorCommand& c) const {
    c = uvms::ActuatorCommand();
    c.vehicle_id(vehicle);
    c.step(k);
    c.t(static_cast<double>(k) * dt);
    c.tau({1e308, -1e308, 1e308, -1e308});  // valid: saturated to the actuator limit
    c.tau_mpc({0.0, 0.0, 0.0, 0.0});
    c.mode(uvms::MODE_RMPF);
    c.weight(1.0);
    c.source("hostile");
    if (kind == "nan" || kind == "inf") c.tau({bad(kind), 0.0, 0.0, 0.0});
    if (kind == "range") c.weight(7.0);
    if (kind == "enum") c.mode(static_cast<uvms::Mode>(9));
    return true;
  }
  bool disturbance(const std::string& kind, std::uint64_t k, uvms::DisturbanceApplied& x) const {
    if (kind == "enum" || kind == "range") return false;  // any finite force is valid (saturated)
    x = uvms::DisturbanceApplied();
    x.vehicle_id(vehicle);
    x.step(k);
    x.t(static_cast<double>(k) * dt);
    x.force({1e308, 1e308, -1e308, 1e308});
    if (fieldKind(kind)) x.force({bad(kind), 0.0, 0.0, 0.0});
    return true;
  }
  bool status(const std::string& kind, std::uint64_t k, uvms::SupervisorStatus& s) const {
    s = uvms::SupervisorStatus();
    s.vehicle_id(vehicle);
    s.mode(uvms::MODE_MPC);  // a forged switch to plain MPC, promised far ahead
    s.previous_mode(uvms::MODE_RMPF);
    s.switch_step(k);
    s.step(k);
    s.t(static_cast<double>(k) * dt);
    s.valid_through_step(k);
    s.blend_from(1.0);
    s.blend_to(0.0);
    s.prev_blend_from(1.0);
    s.prev_blend_to(1.0);
    s.reason("hostile");
    if (kind == "nan" || kind == "inf") s.blend_from(bad(kind));
    if (kind == "range") s.blend_to(3.0);  // a ramp to a weight that does not exist
    if (kind == "enum") s.mode(static_cast<uvms::Mode>(9));
    return true;
  }
};

}  // namespace

int main(int argc, char** argv) {
  d::Waker waker;
  d::SignalWatcher signals([&waker] { waker.requestStop(); });
  std::uint32_t domain = 0;
  std::uint32_t vehicle = 0;
  std::uint64_t per_kind = 10000;
  double rounds_per_s = 1000.0;
  std::uint64_t start_step = 50;
  double dt = 0.001;
  std::string report;
  std::string qos;
  CLI::App app{"hostile publisher of the reliability tests"};
  app.add_option("--domain", domain);
  app.add_option("--qos", qos);
  app.add_option("--vehicle-id", vehicle);
  app.add_option("--per-kind", per_kind, "samples of each kind on each topic");
  app.add_option("--rounds-per-s", rounds_per_s, "rounds (one sample of each kind and topic) per second");
  app.add_option("--start-step", start_step, "begin once the loop passed this step");
  app.add_option("--dt", dt, "the scenario's step [s] (for t)");
  app.add_option("--report", report);
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);

  d::ParticipantOptions popts;
  popts.domain_id = domain;
  popts.name = "hostile";
  popts.realtime_streams = true;  // never blocks on a reader
  if (!qos.empty()) popts.qos = d::splitQosList(qos, "--qos");
  popts.vehicles = {vehicle};
  d::Participant p(popts);
  d::Reader<uvms::PlantState> states(p, d::kPlantStateTopic, d::ReaderOptions{0, &waker});
  d::Writer<uvms::PlantState> w_state(p, d::kPlantStateTopic);
  d::Writer<uvms::PlantState> w_progress(p, d::kPlantProgressTopic);
  d::Writer<uvms::Reference> w_ref(p, d::kReferenceTopic);
  d::Writer<uvms::Compensation> w_comp(p, d::kCompensationTopic);
  d::Writer<uvms::ActuatorCommand> w_cmd(p, d::kActuatorCommandTopic);
  d::Writer<uvms::DisturbanceApplied> w_dist(p, d::kDisturbanceAppliedTopic);
  d::Writer<uvms::SupervisorStatus> w_status(p, d::kSupervisorStatusTopic);

  Counts sent;
  uvms::PlantState newest_state;
  std::uint64_t rounds = 0;
  std::uint64_t j = 0;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / rounds_per_s));
  auto next = std::chrono::steady_clock::now();
  const auto deadline = next + 600s;
  bool started = false;
  while (!waker.stopRequested() && rounds < per_kind && std::chrono::steady_clock::now() < deadline) {
    if (states.latest(vehicle, newest_state)) j = std::max(j, newest_state.step());
    if (!started) {
      if (j < start_step) {
        std::this_thread::sleep_for(5ms);
        continue;
      }
      started = true;
      next = std::chrono::steady_clock::now();
      std::printf("flood starts at step %llu\n", static_cast<unsigned long long>(j));
    }
    for (const char* kind_c : kKinds) {
      const std::string kind = kind_c;
      Forge f{kind == "vehicle" ? vehicle + 7 : vehicle, dt};
      // In the window (j .. j+2, spread over rounds) for the field kinds; far off for the rest.
      std::uint64_t k = j + rounds % 3;
      if (kind == "max_step") k = kMaxStep;
      if (kind == "future") k = j + 5000;
      if (kind == "stale") k = j >= 300 ? j - 300 : 0;
      uvms::PlantState s;
      uvms::Reference r;
      uvms::Compensation c;
      uvms::ActuatorCommand a;
      uvms::DisturbanceApplied x;
      uvms::SupervisorStatus st;
      if (f.state(kind, k, s) && w_state.write(s)) ++sent["PlantState"][kind];
      if (f.state(kind, k, s) && w_progress.write(s)) ++sent["PlantProgress"][kind];
      if (f.reference(kind, k, r) && w_ref.write(r)) ++sent["Reference"][kind];
      if (f.compensation(kind, k, c) && w_comp.write(c)) ++sent["Compensation"][kind];
      if (f.command(kind, k, a) && w_cmd.write(a)) ++sent["ActuatorCommand"][kind];
      if (f.disturbance(kind, k, x) && w_dist.write(x)) ++sent["DisturbanceApplied"][kind];
      if (f.status(kind, k, st) && w_status.write(st)) ++sent["SupervisorStatus"][kind];
    }
    ++rounds;
    next += period;
    std::this_thread::sleep_until(next);
  }
  std::printf("flood ends at step %llu after %llu rounds\n", static_cast<unsigned long long>(j),
              static_cast<unsigned long long>(rounds));
  if (!report.empty()) {
    std::ostringstream prefix;
    prefix << p.native()->guid().guidPrefix;
    nlohmann::json out{{"guid_prefix", prefix.str()}, {"rounds", rounds}, {"sent", sent}, {"end_step", j}};
    std::FILE* file = std::fopen((report + ".tmp").c_str(), "w");
    if (file != nullptr) {
      std::fputs(out.dump(2).c_str(), file);
      std::fclose(file);
      std::rename((report + ".tmp").c_str(), report.c_str());
    }
  }
  return rounds == per_kind ? 0 : 1;
}
