// uvmsctl help [TOPIC]: a short manual page per command (its --help) and per topic: shapes,
// topics, domain, exit-codes.
#include <cstdio>
#include <string>

#include <uvms/runtime/exit_codes.hpp>

#include "sample_json.hpp"
#include "uvmsctl.hpp"

namespace uvms::ctl {

namespace {

constexpr const char* kShapes = R"(SHAPES (uvmsctl inject --shape; tau = t - start, acting for start <= t < start + duration)
  step    amplitude                                        --amplitude [--offset]
  sine    amplitude sin(2 pi f tau + phase)                --frequency|--period [--phase]
  square  +amplitude first half period, -amplitude second  --frequency|--period [--phase]
  ramp    amplitude * tau (amplitude: slope [unit/s])      --duration required
  pulse   amplitude for --width s of each period           --width [--frequency|--period]
  noise   amplitude * N(0, 1), same seed -> same noise      [--seed]
  chirp   sine sweeping --frequency -> --frequency-end     --duration required [--phase]
Every shape takes --offset, --start (now, or a simulation time) and --duration (default:
until cleared). An option the shape does not use is refused (exit 2). Units: N on x, z;
N m on pitch, link. The injector's limits: uvmsctl list.
)";

constexpr const char* kDomain = R"(DOMAIN (every command)
  --domain D, else $UVMS_DDS_DOMAIN, else the domain of the running uvms-launch (written to
  $UVMS_STATE_DIR, else $XDG_RUNTIME_DIR/uvms-rmpf, else /tmp/uvms-rmpf-<uid>, file
  current-run), else 0. QoS: --qos FILES, else $UVMS_QOS_FILES, else config/qos.
  A command that gets no answer names the domain, where it came from and the QoS files.
)";

void printTopics() {
  std::printf("TOPICS (uvmsctl echo TOPIC; docs/topics.md)\n");
  for (const auto& t : echoTopics()) std::printf("  %-30s %s\n", t.spec->name, t.spec->type_name);
}

void printExitCodes() {
  std::printf("EXIT CODES (every uvms program; docs/launch.md)\n");
  for (int c : {runtime::kExitOk, runtime::kExitFailed, runtime::kExitUsage, runtime::kExitNoAnswer,
                runtime::kExitRejected})
    std::printf("  %d  %s\n", c, runtime::exitCodeName(c));
  std::printf("  (2: nothing was sent; 3: nobody answered within --timeout, default %g s)\n",
              runtime::kToolTimeoutS);
}

}  // namespace

Command addHelpCommand(CLI::App& app) {
  auto topic = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand("help", "help on a command or a topic: shapes, topics, domain, exit-codes");
  sub->add_option("topic", *topic, "a command (mode, status, ...) or shapes|topics|domain|exit-codes");
  CLI::App* root = &app;
  return Command{sub, [topic, root](const Global&) {
                   const std::string& t = *topic;
                   if (t.empty()) {
                     std::printf("%s", root->get_formatter()->make_help(root, root->get_name(), CLI::AppFormatMode::Normal).c_str());
                     std::printf("\nuvmsctl help TOPIC: a command, or shapes, topics, domain, exit-codes\n");
                     return kOk;
                   }
                   if (t == "shapes") return std::printf("%s", kShapes), kOk;
                   if (t == "domain") return std::printf("%s", kDomain), kOk;
                   if (t == "topics") return printTopics(), kOk;
                   if (t == "exit-codes") return printExitCodes(), kOk;
                   std::string names;
                   for (const auto* s : root->get_subcommands({})) {
                     if (s->get_name() == t) return std::printf("%s", s->help().c_str()), kOk;
                     names += s->get_name() + ", ";
                   }
                   throw runtime::UsageError("TOPIC: '" + t + "' is not a command or topic (allowed: " + names +
                                             "shapes, topics, domain, exit-codes)");
                 }};
}

}  // namespace uvms::ctl
