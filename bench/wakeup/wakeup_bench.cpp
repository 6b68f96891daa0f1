// The machine's wake-up floor: one thread that does nothing but wake at the loop's rate the
// way the service loop does (condition-variable wait_until on the steady clock, timer slack
// 1 ns, the same applyScheduling), run beside a real-time run. Its late wake-ups are the
// machine's (kernel, other work, the hypervisor), not the loop's: a tick it wakes a whole
// period late is a deadline miss by the plant's definition (Process::runTick) that no
// service could have avoided.
//
//   uvms_bench_wakeup [--rate-hz 1000] [--seconds 60] [--rt-priority 0] [--json-only]
// Prints one JSON line: ticks, wakes a whole period late, wake lateness p50/p99/max [us].
#include <sys/prctl.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <uvms/runtime/scheduling.hpp>
#include <uvms/runtime/stats.hpp>

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

int main(int argc, char** argv) {
  double rate_hz = 1000.0;
  double seconds = 60.0;
  uvms::runtime::SchedulingOptions sched;
  bool json_only = false;
  CLI::App app{"uvms-rmpf wake-up floor: a thread that only wakes at the loop's rate"};
  app.add_option("--rate-hz", rate_hz, "wake-up rate [Hz]")->check(CLI::Range(1.0, 10000.0));
  app.add_option("--seconds", seconds, "how long [s]")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--rt-priority", sched.rt_priority, "SCHED_FIFO priority 1..99; 0 = default scheduler")
      ->check(CLI::Range(0, 99));
  app.add_flag("--json-only", json_only, "print only the JSON line");
  CLI11_PARSE(app, argc, argv);

  const uvms::runtime::SchedulingResult applied =
      uvms::runtime::applyScheduling(sched, uvms::runtime::Path::kCritical);
  for (const auto& w : applied.warnings) std::fprintf(stderr, "uvms_bench_wakeup: %s\n", w.c_str());
  prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);  // as the service loop does

  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_hz));
  const auto n = static_cast<std::size_t>(seconds * rate_hz);
  uvms::runtime::SampleSet late_us(n);  // the loop statistics' own percentiles
  std::mutex m;
  std::condition_variable cv;  // never notified: wait_until is the loop's timed sleep
  std::unique_lock<std::mutex> lock(m);
  std::size_t whole_period = 0;
  const auto first = Clock::now() + period;
  for (std::size_t k = 0; k < n; ++k) {
    const auto due = first + period * static_cast<std::int64_t>(k);
    cv.wait_until(lock, due, [] { return false; });
    const auto late = Clock::now() - due;
    if (late > period) ++whole_period;
    late_us.add(std::chrono::duration<double, std::micro>(late).count());
  }
  const uvms::runtime::Percentiles lateness = late_us.takeWindow();
  nlohmann::json j = {{"bench", "wakeup"},
                      {"rate_hz", rate_hz},
                      {"seconds", seconds},
                      {"scheduler", applied.summary},
                      {"ticks", n},
                      {"whole_period_late", whole_period},
                      {"late_p50_us", lateness.p50},
                      {"late_p99_us", lateness.p99},
                      {"late_max_us", lateness.max}};
  if (!json_only)
    std::fprintf(stderr, "wake-up floor at %.0f Hz (%s): %zu of %zu ticks a whole period late\n", rate_hz,
                 applied.summary.c_str(), whole_period, n);
  std::printf("%s\n", j.dump().c_str());
  return 0;
}
