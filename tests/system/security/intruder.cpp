// Test-only DDS participant for the security tests: joins the domain with whatever
// credentials the environment gives it (UVMS_DDS_SECURITY_DIR / UVMS_DDS_IDENTITY, or none)
// and tries to do what an intruder would: read the status and the plant state, and write a
// mode request, a disturbance request, an actuator command or a plant state (--write).
// Prints one JSON line:
//   {"participant":"created"|"refused", "error":..., "writers":{"mode_request":
//    "refused"|"unmatched"|"matched", ...}, "received":{"status":N, "state":N}}
// --fixes adds "fixes":{"active":B,"discovered":N,"authenticated":N,"derived":N,"reused":N}:
// the Fast DDS 2.9.1 workarounds of this process (uvms::runtime::securityFixes()).
// A writer the local access control refuses is "refused"; one no secured reader accepts
// stays "unmatched". Matched writers really write (so a hole would change the run).
#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <uvms/runtime/signals.hpp>
#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/security.hpp>

namespace {
using namespace std::chrono;
namespace d = uvms::runtime;

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return out + "\"";
}

// Creates the writer, waits for a match and writes `n` samples built by make(i).
template <class T, class Make>
std::string attack(d::Participant& p, const d::TopicSpec& spec, milliseconds wait, Make make) {
  std::unique_ptr<d::Writer<T>> w;
  try {
    w = std::make_unique<d::Writer<T>>(p, spec);
  } catch (const d::DdsError&) {
    return "refused";
  }
  if (!w->waitForMatched(1, wait)) return "unmatched";
  for (int i = 0; i < 20; ++i) w->write(make(i));
  return "matched";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"security test intruder"};
  int domain = 0;
  std::uint32_t vehicle = 0;
  double window_s = 3.0;
  bool read = false;
  bool fixes = false;
  std::vector<std::string> writes;
  app.add_option("--domain", domain)->required();
  app.add_option("--vehicle-id", vehicle);
  app.add_option("--window", window_s, "seconds to wait for matches / samples");
  app.add_flag("--read", read, "also read status and plant state");
  app.add_flag("--fixes", fixes, "also report the Fast DDS workaround counters");
  app.add_option("--write", writes, "mode, disturbance, command, state")->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);  // stdout carries only the JSON line
  const auto window = milliseconds(static_cast<long>(window_s * 1000));

  std::unique_ptr<d::Participant> p;
  try {
    d::ParticipantOptions o;
    o.domain_id = static_cast<std::uint32_t>(domain);
    o.name = "uvms_intruder";
    // In the vehicle's stream partition, like a real attacker would be: only DDS Security
    // may keep its command from the plant.
    o.vehicles = {vehicle};
    p = std::make_unique<d::Participant>(o);
  } catch (const std::exception& e) {
    std::printf("{\"participant\":\"refused\",\"error\":%s}\n", quoted(e.what()).c_str());
    return 0;
  }
  std::unique_ptr<d::Reader<uvms::SupervisorStatus>> status;
  std::unique_ptr<d::Reader<uvms::PlantState>> state;
  if (read) {
    status = std::make_unique<d::Reader<uvms::SupervisorStatus>>(*p, d::kSupervisorStatusTopic);
    state = std::make_unique<d::Reader<uvms::PlantState>>(*p, d::kPlantStateTopic);
  }
  const auto start = steady_clock::now();
  std::ostringstream json;
  json << "{\"participant\":\"created\",\"writers\":{";
  bool first = true;
  for (const auto& what : writes) {
    std::string result;
    if (what == "mode") {
      result = attack<uvms::ModeRequest>(*p, d::kModeRequestTopic, window, [&](int i) {
        uvms::ModeRequest r;
        r.vehicle_id(vehicle);
        r.request_id(9000 + static_cast<std::uint64_t>(i));
        r.requester("intruder");
        r.mode(i % 2 == 0 ? uvms::MODE_HOLD : uvms::MODE_RMPF);
        r.at_time(-1.0);
        return r;
      });
    } else if (what == "disturbance") {
      result = attack<uvms::DisturbanceRequest>(*p, d::kDisturbanceRequestTopic, window, [&](int i) {
        uvms::DisturbanceRequest r;
        r.vehicle_id(vehicle);
        r.request_id(9100 + static_cast<std::uint64_t>(i));
        r.requester("intruder");
        r.op(uvms::DISTURBANCE_ADD);
        r.axis(static_cast<std::uint32_t>(i % 4));
        r.shape(uvms::SHAPE_STEP);
        r.amplitude(500.0);
        r.start(-1.0);
        return r;
      });
    } else if (what == "command") {
      result = attack<uvms::ActuatorCommand>(*p, d::kActuatorCommandTopic, window, [&](int i) {
        uvms::ActuatorCommand c;
        c.vehicle_id(vehicle);
        c.step(static_cast<std::uint64_t>(i));
        c.tau({1e4, 1e4, 1e4, 1e4});
        c.source("intruder");
        return c;
      });
    } else if (what == "state") {  // the plant's output: a service identity's forgery
      result = attack<uvms::PlantState>(*p, d::kPlantStateTopic, window, [&](int i) {
        uvms::PlantState st;
        st.vehicle_id(vehicle);
        st.step(static_cast<std::uint64_t>(i));
        st.q({50.0, 50.0, 1.0, 1.0});
        return st;
      });
    } else {
      std::fprintf(stderr, "intruder: --write: unknown '%s' (allowed: mode, disturbance, command, state)\n",
                   what.c_str());
      return 2;
    }
    json << (first ? "" : ",") << quoted(what) << ":" << quoted(result);
    first = false;
  }
  json << "}";
  if (read) {
    std::this_thread::sleep_until(start + window);
    json << ",\"received\":{\"status\":" << status->counters().received
         << ",\"state\":" << state->counters().received << "}";
  }
  if (fixes) {
    const d::SecurityFixes f = d::securityFixes();
    json << ",\"fixes\":{\"active\":" << (f.active ? "true" : "false")
         << ",\"discovered\":" << f.discovery_matches
         << ",\"authenticated\":" << f.key_exchange_matches << ",\"derived\":" << f.session_keys_derived
         << ",\"reused\":" << f.session_keys_reused << "}";
  }
  json << "}";
  std::printf("%s\n", json.str().c_str());
  std::fflush(stdout);
  return 0;  // readers, writers, then the participant (secured processes must clean up)
}
