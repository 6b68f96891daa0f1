// uvmsctl plot [--window S] [--save F.png [--after S]] [--csv FILE]: a live plot of the
// running vehicle. The code behind `uvmsctl record` joins its streams into a CSV (a
// temporary one unless --csv) while `tools/plot live` follows that file: tracking error,
// command and compensation over the last S seconds, mode switches and holds marked. With
// --save the plotter draws once after --after seconds, writes the PNG and both stop.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <vector>

#include <uvms/runtime/signals.hpp>

#include "uvmsctl.hpp"

extern char** environ;

namespace uvms::ctl {

namespace {

struct PlotArgs {
  std::string window, save, after, csv, timeout, vehicle_id;
};

/// $UVMS_PLOT, else the repository's tools/plot (compiled in).
std::string plotScript() {
  if (const char* p = std::getenv("UVMS_PLOT"); p != nullptr && *p != '\0') return p;
  return UVMS_PLOT_SCRIPT;
}

int runPlot(const Global& g, const PlotArgs& a) {
  // Checked here, so the plotter never sees a value it would read differently.
  if (!a.window.empty()) (void)runtime::parseNumber("--window", a.window, 0.0, 3600.0, true);
  if (!a.after.empty()) (void)runtime::parseNumber("--after", a.after, 0.0, 3600.0, true);
  if (!a.after.empty() && a.save.empty()) throw runtime::UsageError("--after: only with --save F.png");
  if (!a.save.empty() && (a.save.size() < 5 || a.save.substr(a.save.size() - 4) != ".png"))
    throw runtime::UsageError("--save: must name a .png file (got '" + a.save + "')");
  if (a.save.empty() && std::getenv("DISPLAY") == nullptr)
    throw runtime::UsageError("no display (DISPLAY is unset): give --save F.png");
  const double timeout = timeoutOf(a.timeout);
  (void)vehicleOf(a.vehicle_id);
  const std::string script = plotScript();
  if (::access(script.c_str(), X_OK) != 0)
    throw runtime::UsageError("the plotter '" + script + "' is not executable (set $UVMS_PLOT)");

  namespace fs = std::filesystem;
  std::string dir, csv = a.csv;
  if (csv.empty()) {
    char tmpl[] = "/tmp/uvmsctl-plot-XXXXXX";
    if (::mkdtemp(tmpl) == nullptr) throw std::runtime_error("cannot create a temporary folder");
    dir = tmpl;
    csv = dir + "/live.csv";
  }
  runtime::Waker waker;
  runtime::SignalWatcher signals([&waker] { waker.requestStop(); });  // Ctrl-C stops both
  RecordArgs ra;
  ra.out = csv;
  ra.timeout = a.timeout;
  ra.vehicle_id = a.vehicle_id;
  std::atomic<int> record_rc{-1};
  std::thread recorder([&] { record_rc = record(g, ra, waker, true).code(); });

  // The plotter waits for rows as long as the recorder does for a first state, plus discovery.
  const std::string wait = std::to_string(timeout + 5.0);
  std::vector<std::string> args{script, "live", csv, "--window", a.window.empty() ? "20" : a.window};
  if (!a.save.empty()) args.insert(args.end(), {"--save", a.save, "--after", a.after.empty() ? "5" : a.after, "--timeout", wait});
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t child = -1;
  int status = 0;
  if (::posix_spawn(&child, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "uvmsctl plot: cannot start %s\n", script.c_str());
    child = -1;
  }
  bool exited = child < 0;
  while (!exited) {
    if (::waitpid(child, &status, WNOHANG) == child) {
      exited = true;
      break;
    }
    if (waker.stopRequested() || record_rc == kNoAnswer || record_rc == kUsage) {
      ::kill(child, SIGTERM);
      ::waitpid(child, &status, 0);
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  waker.requestStop();
  recorder.join();
  if (!dir.empty()) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  if (record_rc == kNoAnswer || record_rc == kUsage) return record_rc;
  if (child < 0) return kDdsError;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? kOk : kDdsError;
}

}  // namespace

Command addPlotCommand(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  CLI::App* sub = app.add_subcommand(
      "plot", "live plot of the running vehicle (tracking error, command, compensation)");
  sub->add_option("--window", a->window, "seconds shown (default 20)");
  sub->add_option("--save", a->save, "write this PNG instead of a window (headless), then exit");
  sub->add_option("--after", a->after, "with --save: draw after S seconds of rows (default 5)");
  sub->add_option("--csv", a->csv, "keep the recording plotted in this CSV (default: a temporary file)");
  addTimeout(sub, a->timeout);
  addVehicle(sub, a->vehicle_id);
  return Command{sub, [a](const Global& g) { return runPlot(g, *a); }};
}

}  // namespace uvms::ctl
