// Test peer for the plant/reference/disturbance smoke tests. Modes:
//  command: answers every PlantState(k), k < steps, with ActuatorCommand(k) (PD on the
//           reference it receives, or zero without one), optionally after a delay, sent twice
//           (duplicate) and with a stale repeat every 100 steps; exits 0 on PlantState(steps).
//  request: sends DisturbanceRequests (an invalid axis, a NaN amplitude, a valid ADD, a
//           CLEAR_ID of an unknown id) and prints one "ACK ..." line per RequestAck.
//  flood:   the hostile publisher of the reliability tests: for every PlantState(j) it sees,
//           floods commands, disturbances, references and compensations with NaN/inf for the pending steps
//           j..j+3, huge values for other vehicles and for stale steps (j-2, twice), and
//           every 10 ms invalid mode and disturbance requests; exits 0 on PlantState(steps)
//           after writing what it sent to --report. Everything it sends must be filtered:
//           a finite in-range sample for a pending step is indistinguishable from the real
//           controller's without DDS Security (docs/reliability.md).
//  teardown: deletes a writer whose history its (stopped) reader has not acknowledged.
//  state-readers: a PlantState writer that writes nothing; prints "READERS n AT t" (t: s since
//           it started) whenever its matched reader count changes, for --seconds.
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include <uvms/conversions/conversions.hpp>
#include <uvms/runtime/signals.hpp>
#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/teardown_watchdog.hpp>

namespace {
using namespace std::chrono_literals;
namespace d = uvms::runtime;
namespace conv = uvms::conversions;

d::BoundedExit runCommand(d::Participant& p, d::Waker& waker, std::uint32_t vehicle, std::uint64_t steps,
                          int delay_us, bool duplicate) {
  d::Reader<uvms::PlantState> states(p, d::kPlantStateTopic, d::ReaderOptions{64, &waker});
  d::Writer<uvms::ActuatorCommand> commands(p, d::kActuatorCommandTopic);
  d::Reader<uvms::Reference> references(p, d::kReferenceTopic);  // so uvms-reference has a reader
  uvms::PlantState s;
  uvms::ActuatorCommand c;
  uvms::ActuatorCommand previous;
  bool have_previous = false;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (!waker.stopRequested() && std::chrono::steady_clock::now() < deadline) {
    if (!waker.waitFor(100ms, [&] { return states.queued() > 0; })) continue;
    while (states.pop(s)) {
      if (s.vehicle_id() != vehicle) continue;
      if (s.step() >= steps) {
        std::printf("FINAL %llu\n", static_cast<unsigned long long>(s.step()));
        return 0;
      }
      if (delay_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
      // Damping only: keeps the free plant tame over a short run.
      uvms::rmpf::ControlOutput out;
      const uvms::plant::Vec4 qd = conv::toVec4(s.qd());
      out.tau = -20.0 * qd;
      out.tau_mpc = out.tau;
      out.weight = 0.0;
      conv::toIdl(out, uvms::MODE_MPC, "test_peer", conv::Stamp{vehicle, s.step(), s.t()}, c);
      if (have_previous && s.step() % 100 == 50) commands.write(previous);  // stale
      commands.write(c);
      if (duplicate) commands.write(c);
      previous = c;
      have_previous = true;
    }
  }
  std::printf("NO FINAL STATE\n");
  return 1;
}

d::BoundedExit runFlood(d::Participant& p, d::Waker& waker, std::uint32_t vehicle, std::uint64_t steps,
                        const std::string& report) {
  d::Reader<uvms::PlantState> states(p, d::kPlantStateTopic, d::ReaderOptions{64, &waker});
  // One writer per vehicle and topic: a KEEP_ALL writer of two instances written unevenly
  // frees samples out of sequence order, and Fast DDS 2.9 then sends every reader a GAP per
  // hole with each 5 ms heartbeat, handled per sequence number in its receive thread. That
  // protocol-level flood (docs/reliability.md) crawled the loop; this test is about samples.
  d::Writer<uvms::ActuatorCommand> commands(p, d::kActuatorCommandTopic), foreign_commands(p, d::kActuatorCommandTopic);
  d::Writer<uvms::DisturbanceApplied> disturbances(p, d::kDisturbanceAppliedTopic),
      foreign_disturbances(p, d::kDisturbanceAppliedTopic);
  d::Writer<uvms::Reference> references(p, d::kReferenceTopic), foreign_references(p, d::kReferenceTopic);
  d::Writer<uvms::Compensation> compensations(p, d::kCompensationTopic),
      foreign_compensations(p, d::kCompensationTopic);
  d::Writer<uvms::ModeRequest> modes(p, d::kModeRequestTopic);
  d::Writer<uvms::DisturbanceRequest> dist_requests(p, d::kDisturbanceRequestTopic);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::uint64_t n_cmd = 0, n_dist = 0, n_ref = 0, n_comp = 0, n_req = 0;
  auto command = [&](std::uint32_t v, std::uint64_t k, double value) {
    uvms::ActuatorCommand c;
    c.vehicle_id(v);
    c.step(k);
    c.t(static_cast<double>(k) * 0.001);
    c.tau({value, -value, value, value});
    c.tau_mpc({value, value, value, value});
    c.source("hostile");
    (v == vehicle ? commands : foreign_commands).write(c);
    ++n_cmd;
  };
  auto disturbance = [&](std::uint32_t v, std::uint64_t k, double value) {
    uvms::DisturbanceApplied x;
    x.vehicle_id(v);
    x.step(k);
    x.force({value, value, -value, value});
    (v == vehicle ? disturbances : foreign_disturbances).write(x);
    ++n_dist;
  };
  auto reference = [&](std::uint32_t v, std::uint64_t k, double value) {
    uvms::Reference r;
    r.vehicle_id(v);
    r.step(k);
    r.q({value, 0.0, value, 0.0});
    r.qd({0.0, value, 0.0, 0.0});
    r.qdd({0.0, 0.0, 0.0, value});
    (v == vehicle ? references : foreign_references).write(r);
    ++n_ref;
  };
  auto compensation = [&](std::uint32_t v, std::uint64_t k, double value) {
    uvms::Compensation c;
    c.vehicle_id(v);
    c.step(k);
    c.t(static_cast<double>(k) * 0.001);
    c.delta_est({value, value, value, value});
    c.rho({0.0, value, 0.0, 0.0});
    c.u_fuzzy({value, 0.0, 0.0, 0.0});
    c.total({value, value, -value, value});
    c.weight(1.0);
    (v == vehicle ? compensations : foreign_compensations).write(c);
    ++n_comp;
  };
  std::uint64_t request_id = 1000;
  auto requests = [&] {
    uvms::ModeRequest m;
    m.vehicle_id(vehicle);
    m.request_id(request_id++);
    m.requester("hostile");
    m.mode(static_cast<uvms::Mode>(9));  // no such mode
    m.at_time(-1.0);
    modes.write(m);
    m.request_id(request_id++);
    m.mode(uvms::MODE_HOLD);
    m.at_time(nan);
    modes.write(m);
    m.request_id(request_id++);
    m.vehicle_id(vehicle + 1);  // someone else's vehicle
    m.at_time(-1.0);
    modes.write(m);
    uvms::DisturbanceRequest r;
    r.vehicle_id(vehicle);
    r.request_id(request_id++);
    r.requester("hostile");
    r.op(uvms::DISTURBANCE_ADD);
    r.axis(0);
    r.shape(uvms::SHAPE_STEP);
    r.amplitude(inf);
    dist_requests.write(r);
    r.request_id(request_id++);
    r.amplitude(1.0);
    r.axis(9);
    dist_requests.write(r);
    n_req += 5;
  };
  uvms::PlantState s;
  std::uint64_t newest = 0;
  bool seen = false;
  auto next_requests = std::chrono::steady_clock::now();
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  while (!waker.stopRequested() && std::chrono::steady_clock::now() < deadline) {
    waker.waitFor(1ms, [&] { return states.queued() > 0; });
    bool advanced = false;
    while (states.pop(s)) {
      if (s.vehicle_id() != vehicle) continue;
      if (!seen || s.step() > newest) advanced = true;
      newest = seen ? std::max(newest, s.step()) : s.step();
      seen = true;
    }
    if (seen && newest >= steps) break;
    if (std::chrono::steady_clock::now() >= next_requests) {
      requests();
      next_requests += 10ms;
    }
    if (!advanced) continue;
    const std::uint64_t j = newest;
    for (std::uint64_t k = j; k <= j + 3; ++k) {
      command(vehicle, k, nan);
      command(vehicle, k, -inf);
      disturbance(vehicle, k, inf);
      reference(vehicle, k, nan);
      compensation(vehicle, k, nan);
      compensation(vehicle, k, inf);
    }
    command(vehicle + 1, j, 1e300);
    disturbance(vehicle + 1, j, -1e300);
    reference(vehicle + 1, j, 1e300);
    compensation(vehicle + 1, j, 1e300);
    if (j >= 2) {
      for (int twice = 0; twice < 2; ++twice) {  // stale and duplicated
        command(vehicle, j - 2, 1e300);
        disturbance(vehicle, j - 2, 1e300);
      }
    }
  }
  const bool ok = seen && newest >= steps;
  std::printf(ok ? "FINAL %llu\n" : "NO FINAL STATE (newest %llu)\n",
              static_cast<unsigned long long>(newest));
  if (!report.empty()) {
    std::FILE* f = std::fopen((report + ".tmp").c_str(), "w");
    if (f != nullptr) {
      std::fprintf(f,
                   "{\"commands\": %llu, \"disturbances\": %llu, \"references\": %llu, "
                   "\"compensations\": %llu, \"requests\": %llu}\n",
                   static_cast<unsigned long long>(n_cmd), static_cast<unsigned long long>(n_dist),
                   static_cast<unsigned long long>(n_ref), static_cast<unsigned long long>(n_comp),
                   static_cast<unsigned long long>(n_req));
      std::fclose(f);
      std::rename((report + ".tmp").c_str(), report.c_str());
    }
  }
  return ok ? 0 : 1;
}

d::BoundedExit runRequests(d::Participant& p, d::Waker& waker, std::uint32_t vehicle) {
  d::Writer<uvms::DisturbanceRequest> requests(p, d::kDisturbanceRequestTopic);
  d::Reader<uvms::RequestAck> acks(p, d::kRequestAckTopic, d::ReaderOptions{64, &waker});
  if (!requests.waitForMatched(1, 10000ms, &waker) || !acks.waitForMatched(1, 10000ms, &waker)) {
    std::printf("NO MATCH\n");
    return 1;
  }
  std::this_thread::sleep_for(200ms);
  auto base = [&](std::uint64_t id) {
    uvms::DisturbanceRequest r;
    r.vehicle_id(vehicle);
    r.request_id(id);
    r.requester("uvms_test_peer");
    r.op(uvms::DISTURBANCE_ADD);
    r.axis(0);
    r.shape(uvms::SHAPE_STEP);
    r.amplitude(5.0);
    r.start(-1.0);
    r.duration(0.0);
    return r;
  };
  uvms::DisturbanceRequest bad_axis = base(101);
  bad_axis.axis(7);
  uvms::DisturbanceRequest bad_amp = base(102);
  bad_amp.amplitude(std::numeric_limits<double>::quiet_NaN());
  uvms::DisturbanceRequest good = base(103);
  uvms::DisturbanceRequest bad_clear = base(104);
  bad_clear.op(uvms::DISTURBANCE_CLEAR_ID);
  bad_clear.disturbance_id(999);
  for (const auto* r : {&bad_axis, &bad_amp, &good, &bad_clear}) requests.write(*r);
  int answered = 0;
  uvms::RequestAck a;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (answered < 4 && !waker.stopRequested() && std::chrono::steady_clock::now() < deadline) {
    waker.waitFor(100ms, [&] { return acks.queued() > 0; });
    while (acks.pop(a)) {
      std::printf("ACK id=%llu service=%s accepted=%d assigned=%u reason=%s\n",
                  static_cast<unsigned long long>(a.request_id()), a.service().c_str(),
                  a.accepted() ? 1 : 0, a.assigned_id(), a.reason().c_str());
      ++answered;
    }
  }
  std::fflush(stdout);
  return answered == 4 ? 0 : 1;
}
d::BoundedExit runStateReaders(d::Participant& p, d::Waker& waker, double seconds) {
  d::Writer<uvms::PlantState> states(p, d::kPlantStateTopic);
  const auto start = std::chrono::steady_clock::now();
  int last = -1;
  while (!waker.stopRequested() && std::chrono::steady_clock::now() - start < std::chrono::duration<double>(seconds)) {
    const int m = states.matched();
    if (m != last) {
      std::printf("READERS %d AT %.3f\n", m,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      last = m;
    }
    std::this_thread::sleep_for(20ms);
  }
  return 0;
}

/// teardown: the reader process `stop_pid` stops acknowledging (SIGSTOP once matched), a
/// KEEP_ALL writer fills its history with unacknowledged commands for `instances` vehicles,
/// and the writer is deleted; prints how long the deletion took. Fast DDS 2.9.1 can hang
/// there (its heartbeat walking a half-released history); runtime::Writer must not.
d::BoundedExit runTeardown(d::Participant& p, d::Waker& waker, int stop_pid, std::uint32_t instances) {
  if (stop_pid <= 0) {  // kill(0 or -1, SIGSTOP) would stop the caller's process group or everything
    std::printf("teardown needs --stop-pid PID > 0\n");
    return 2;
  }
  auto commands = std::make_unique<d::Writer<uvms::ActuatorCommand>>(p, d::kActuatorCommandTopic);
  if (!commands->waitForMatched(1, 10000ms, &waker)) {
    std::printf("NO MATCH\n");
    return 1;
  }
  if (kill(stop_pid, SIGSTOP) != 0) {
    std::printf("CANNOT STOP %d\n", stop_pid);
    return 1;
  }
  std::this_thread::sleep_for(100ms);  // acknowledgements in flight land before the writes
  uvms::ActuatorCommand c;
  c.source("test_peer");
  std::uint64_t written = 0;
  for (std::uint64_t k = 0; k < 256; ++k)  // a full history per instance (max_samples_per_instance)
    for (std::uint32_t v = 0; v < instances; ++v) {
      c.vehicle_id(v);
      c.step(k);
      if (commands->tryWrite(c)) ++written;
    }
  std::printf("WROTE %llu\n", static_cast<unsigned long long>(written));
  const auto start = std::chrono::steady_clock::now();
  commands.reset();
  std::printf("DELETED IN %.1f ms\n",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  kill(stop_pid, SIGCONT);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  d::Waker waker;
  d::SignalWatcher signals([&waker] { waker.requestStop(); });
  std::string mode = "command";
  std::uint32_t domain = 0;
  std::uint32_t vehicle = 0;
  std::uint64_t steps = 0;
  int delay_us = 0;
  bool duplicate = false;
  CLI::App app{"test peer: commands, requests and hostile samples"};
  app.add_option("mode", mode)->check(CLI::IsMember({"command", "request", "flood", "state-readers", "teardown"}));
  std::string report;
  app.add_option("--report", report, "flood: JSON file of the counts sent");
  std::string qos;
  app.add_option("--domain", domain);
  app.add_option("--qos", qos);
  app.add_option("--vehicle-id", vehicle);
  app.add_option("--steps", steps);
  app.add_option("--delay-us", delay_us);
  app.add_flag("--duplicate", duplicate);
  double seconds = 10.0;
  app.add_option("--seconds", seconds, "state-readers: how long to watch");
  int stop_pid = 0;
  app.add_option("--stop-pid", stop_pid, "teardown: the reader's process, stopped once matched");
  std::uint32_t instances = 64;
  app.add_option("--instances", instances, "teardown: vehicles written to");
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  d::ParticipantOptions popts;
  popts.domain_id = domain;
  popts.name = "uvms_test_peer";
  if (!qos.empty()) popts.qos = d::splitQosList(qos, "--qos");
  popts.vehicles = {vehicle};  // inside the vehicle's partition, where its services listen
  // The participant lives in here, so its deletion too runs under the bound the returned
  // code arms (a test waits a few seconds for the peer, not forever).
  auto serve = [&]() -> d::BoundedExit {
    d::Participant participant(popts);
    if (mode == "flood") return runFlood(participant, waker, vehicle, steps, report);
    if (mode == "teardown") return runTeardown(participant, waker, stop_pid, instances);
    if (mode == "state-readers") return runStateReaders(participant, waker, seconds);
    if (mode == "command") return runCommand(participant, waker, vehicle, steps, delay_us, duplicate);
    return runRequests(participant, waker, vehicle);
  };
  return serve().code();
}
