// Transport floor: bare Fast DDS ping-pong between two processes with the product's message
// types (ping = PlantState, pong = ActuatorCommand) and the "uvms.bench" profile (RELIABLE,
// KEEP_LAST 1). The ponger echoes from a thread of its own (the listener stores and wakes it,
// it writes): two thread wake-ups per hop, the classic pattern, so the figure is the floor
// the distributed loop is judged against. Run once per transport: the
// default shm_udp.xml (SHM + UDPv4: SHM carries local traffic) and udp.xml (UDP only).
//
// --qos-dir with data sharing in "uvms.bench" and --loan (the ping written from a loaned
// sample, PlantState being a plain type) ask for Fast DDS's zero-copy path. Fast DDS 2.9
// turns data sharing off for keyed types, and every stream of ours is keyed by vehicle:
// the JSON says whether the ping type is keyed, so a report can tell what was measured.
//
//   uvms_bench_transport [--transport shm|udp|both] [--samples N] [--warmup N] [--loan] [--json-only]
// Prints p50/p90/p99/max round trip [us] and one JSON line per transport on stdout.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/signals.hpp>
#include <uvms/runtime/topics.hpp>
#include <uvms/stats/log_histogram.hpp>

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;
using namespace uvms::runtime;

constexpr std::uint32_t kVehicle = 1;

struct Options {
  std::string transport = "both";
  int samples = 2000;
  int warmup = 200;
  bool json_only = false;
  bool loan = false;  // write each ping into a sample loaned from the writer
  std::string role;  // "" (driver), "ping", "pong": internal
  std::string qos_file;
  std::uint32_t domain = 0;
  std::string qos_dir = UVMS_QOS_DIR;
};

ParticipantOptions benchParticipant(const Options& o, const char* name) {
  ParticipantOptions p;
  p.domain_id = o.domain;
  p.name = name;
  p.qos = {o.qos_file};
  return p;
}

int runPong(const Options& o) {
  Waker waker;
  SignalWatcher signals([&waker] { waker.requestStop(); });
  Participant participant(benchParticipant(o, "uvms_bench_pong"));
  Reader<uvms::PlantState> ping(participant, kBenchPingTopic, {0, &waker, 1});
  Writer<uvms::ActuatorCommand> pong(participant, kBenchPongTopic);
  uvms::PlantState in;
  uvms::ActuatorCommand out;
  out.vehicle_id(kVehicle);
  out.source("bench_pong");
  std::uint64_t seen = 0;
  while (!waker.stopRequested()) {
    waker.waitFor(std::chrono::milliseconds(200), [&] { return ping.latestUpdates() != seen; });
    const std::uint64_t updates = ping.latestUpdates();
    if (updates == seen || !ping.latest(kVehicle, in)) continue;
    seen = updates;
    out.step(in.step());
    out.t(in.t());
    out.tau(in.q());
    out.tau_mpc(in.qd());
    pong.write(out);
  }
  return 0;
}

int runPing(const Options& o, const std::string& label) {
  Waker waker;
  SignalWatcher signals([&waker] { waker.requestStop(); });
  Participant participant(benchParticipant(o, "uvms_bench_ping"));
  Writer<uvms::PlantState> ping(participant, kBenchPingTopic);
  Reader<uvms::ActuatorCommand> pong(participant, kBenchPongTopic, {0, &waker, 1});
  if (!ping.waitForMatched(1, std::chrono::seconds(15), &waker) ||
      !pong.waitForMatched(1, std::chrono::seconds(15), &waker)) {
    std::fprintf(stderr, "bench: ponger not discovered within 15 s\n");
    return 1;
  }
  uvms::PlantState out;
  out.vehicle_id(kVehicle);
  uvms::ActuatorCommand in;
  in.source("bench_pong");
  // The loop statistics' percentiles (within 0.8 %), so the ratios to the round trip compare
  // like with like.
  uvms::stats::LogHistogram rtt_us;
  int timeouts = 0;
  int warmup_timeouts = 0;
  const int total = o.warmup + o.samples;
  for (int i = 0; i < total && !waker.stopRequested(); ++i) {
    const auto step = static_cast<std::uint64_t>(i);
    out.step(step);
    out.t(0.01 * i);
    out.q({0.1 * i, 0.2, 0.3, 0.4});
    const auto t0 = Clock::now();
    if (o.loan) {
      // Zero-copy write: fill the writer's own buffer (in the shared segment with data
      // sharing), then hand it back. Loaning needs a plain type; PlantState is one.
      void* buffer = nullptr;
      if (ping.native()->loan_sample(buffer) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        std::fprintf(stderr, "bench: loan_sample refused (not a plain type, or the pool is empty)\n");
        return 1;
      }
      *static_cast<uvms::PlantState*>(buffer) = out;
      ping.native()->write(buffer);
    } else {
      ping.write(out);
    }
    const bool got = waker.waitFor(std::chrono::seconds(1), [&] {
      return pong.latest(kVehicle, in) && in.step() == step;
    });
    const auto t1 = Clock::now();
    if (!got) {
      // Matching is one-sided: the first pong can go out before the ponger's writer knows
      // this reader (VOLATILE: lost). A warm-up loss is discovery's, a measured one the
      // transport's.
      ++(i < o.warmup ? warmup_timeouts : timeouts);
      continue;
    }
    if (i >= o.warmup)
      rtt_us.add(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  const double p50 = rtt_us.quantile(0.50), p90 = rtt_us.quantile(0.90);
  const double p99 = rtt_us.quantile(0.99), mx = rtt_us.max(), mn = rtt_us.min();
  const auto ping_bytes = uvms::PlantState::getCdrSerializedSize(out);
  const auto pong_bytes = uvms::ActuatorCommand::getCdrSerializedSize(in);
  if (!o.json_only)
    std::printf("transport %-4s (%s): %zu round trips, %d timeouts, ping %zu B, pong %zu B: "
                "min %.0f  p50 %.0f  p90 %.0f  p99 %.0f  max %.0f us\n",
                label.c_str(), participant.transportSummary().c_str(), static_cast<std::size_t>(rtt_us.count()),
                timeouts, ping_bytes, pong_bytes, mn, p50, p90, p99, mx);
  nlohmann::json j = {{"bench", "transport"},
                      {"transport", label},
                      {"participant_transports", participant.transportSummary()},
                      {"qos_files", participant.qosSource().describe()},
                      {"profile", kBenchPingTopic.profile},
                      {"ping_loaned", o.loan},
                      {"ping_type_keyed", uvms::PlantStatePubSubType().m_isGetKeyDefined},
                      {"ping_bytes", ping_bytes},
                      {"pong_bytes", pong_bytes},
                      {"samples", static_cast<std::size_t>(rtt_us.count())},
                      {"warmup", o.warmup},
                      {"timeouts", timeouts},
                      {"warmup_timeouts", warmup_timeouts},
                      {"min_us", mn},
                      {"p50_us", p50},
                      {"p90_us", p90},
                      {"p99_us", p99},
                      {"max_us", mx}};
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
  return (timeouts == 0 && rtt_us.count() > 0) ? 0 : 1;
}

pid_t spawnSelf(const char* self, const std::vector<std::string>& args) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(self));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, self, nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

int waitChild(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"uvms-rmpf DDS transport floor: two-process ping-pong"};
  app.add_option("--transport", o.transport, "shm | udp | both")
      ->check(CLI::IsMember({"shm", "udp", "both"}));
  app.add_option("--samples", o.samples, "measured round trips")->check(CLI::PositiveNumber);
  app.add_option("--warmup", o.warmup, "unmeasured round trips first")->check(CLI::NonNegativeNumber);
  app.add_flag("--json-only", o.json_only, "print only the JSON lines");
  app.add_flag("--loan", o.loan, "write each ping from a sample loaned by the writer (zero-copy with data sharing)");
  app.add_option("--qos-dir", o.qos_dir, "directory holding endpoints.xml, shm_udp.xml and udp.xml");
  app.add_option("--domain", o.domain, "DDS domain (default: derived from the pid)");
  app.add_option("--role", o.role, "internal: ping | pong")->group("");
  app.add_option("--qos", o.qos_file, "internal: the transport choice's XML file")->group("");
  CLI11_PARSE(app, argc, argv);

  if (o.role == "pong") return runPong(o);
  if (o.role == "ping") return runPing(o, o.transport);

  if (o.domain == 0) o.domain = 20 + static_cast<std::uint32_t>(getpid() % 150);
  std::vector<std::string> labels;
  if (o.transport == "shm" || o.transport == "both") labels.push_back("shm");
  if (o.transport == "udp" || o.transport == "both") labels.push_back("udp");
  int worst = 0;
  for (const auto& label : labels) {
    const std::string qos = o.qos_dir + (label == "shm" ? "/shm_udp.xml" : "/udp.xml");
    const std::vector<std::string> common = {"--qos", qos, "--domain", std::to_string(o.domain),
                                             "--transport", label};
    std::vector<std::string> pong_args = common;
    pong_args.insert(pong_args.end(), {"--role", "pong"});
    std::vector<std::string> ping_args = common;
    ping_args.insert(ping_args.end(), {"--role", "ping", "--samples", std::to_string(o.samples),
                                       "--warmup", std::to_string(o.warmup)});
    if (o.json_only) ping_args.push_back("--json-only");
    if (o.loan) ping_args.push_back("--loan");
    const pid_t pong = spawnSelf("/proc/self/exe", pong_args);
    const pid_t ping = spawnSelf("/proc/self/exe", ping_args);
    if (pong < 0 || ping < 0) {
      std::fprintf(stderr, "bench: cannot spawn itself\n");
      return 1;
    }
    const int ping_rc = waitChild(ping);
    kill(pong, SIGTERM);
    const int pong_rc = waitChild(pong);
    if (ping_rc != 0 || pong_rc != 0)
      std::fprintf(stderr, "bench: %s ping exit %d, pong exit %d\n", label.c_str(), ping_rc,
                   pong_rc);
    worst = std::max({worst, ping_rc, pong_rc});
  }
  return worst;
}
