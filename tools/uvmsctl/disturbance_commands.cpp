// uvmsctl inject | clear | list: DisturbanceRequests to the disturbance injector, each
// succeeding only on its RequestAck, and the injector's DisturbanceList (transient-local).
// Input is checked twice before anything is written: its form without DDS (exit 2 at once),
// then its ranges against the limits the running injector publishes (the same checkAdd the
// injector runs on every request, whoever sends it).
#include <chrono>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <uvms/runtime/topics.hpp>
#include <uvms/plant/model.hpp>
#include <uvms/sim/disturbance.hpp>

#include "request_check.hpp"
#include "sample_json.hpp"
#include "uvmsctl.hpp"

namespace uvms::ctl {

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr const char* kInjector = "disturbance injector";

struct Deadline {
  explicit Deadline(double seconds)
      : end(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(seconds))) {}
  milliseconds left() const {
    return std::max(milliseconds(0),
                    std::chrono::duration_cast<milliseconds>(end - Clock::now()));
  }
  Clock::time_point end;
};

/// Waits for the injector's DisturbanceList of vehicle_id; false on timeout.
bool latestList(runtime::Reader<::uvms::DisturbanceList>& reader, runtime::Waker& waker,
                std::uint32_t vehicle_id, const Deadline& d, ::uvms::DisturbanceList& out) {
  while (!reader.latest(vehicle_id, out)) {
    if (d.left().count() == 0) return false;
    waker.waitFor(std::min(d.left(), milliseconds(100)),
                   [&] { return reader.latest(vehicle_id, out); });
  }
  return true;
}

/// One request/ack exchange with the injector. Prints the outcome; returns the exit code.
runtime::BoundedExit sendRequest(const Global& g, ::uvms::DisturbanceRequest& req, double timeout,
                                 const std::function<int(const ::uvms::DisturbanceList&)>& precheck) {
  const Deadline d(timeout);
  auto participant = makeParticipant(g, "disturbance");
  runtime::Waker waker;
  runtime::Reader<::uvms::DisturbanceList> lists(*participant, runtime::kDisturbanceListTopic,
                                             {0, &waker, 8});
  runtime::Reader<::uvms::RequestAck> acks(*participant, runtime::kRequestAckTopic, {16, &waker});
  runtime::Writer<::uvms::DisturbanceRequest> writer(*participant, runtime::kDisturbanceRequestTopic);
  ::uvms::DisturbanceList list;
  if (!latestList(lists, waker, req.vehicle_id(), d, list)) return noAnswer(g, kInjector, timeout);
  if (precheck) {
    const int rc = precheck(list);
    if (rc != kOk) return rc;
  }
  // Requests and acks are volatile: both directions matched before writing.
  if (!writer.waitForMatched(1, d.left()) || !acks.waitForMatched(1, d.left()))
    return noAnswer(g, kInjector, timeout);
  const auto id = (static_cast<std::uint64_t>(::getpid()) << 32) ^
                  static_cast<std::uint64_t>(Clock::now().time_since_epoch().count());
  req.request_id(id);
  req.requester("uvmsctl");
  if (!writer.write(req)) {
    std::fprintf(stderr, "uvmsctl: the request could not be written\n");
    return kDdsError;
  }
  const int rc = awaitAck(writer, acks, waker, req, "disturbance", d.end);
  if (rc != kNoAnswer) return rc;
  return noAnswer(g, kInjector, timeout);
}

// ---- inject ----

struct InjectArgs {
  std::string axis;
  std::string shape;
  std::string amplitude, frequency, frequency_end, period, phase, offset, start, duration, width, seed;
  std::string timeout, vehicle_id;
};

int usage(const std::string& msg) {
  std::fprintf(stderr, "uvmsctl inject: %s\n", msg.c_str());
  return kUsage;
}

/// checkAdd names IDL fields; the operator typed options.
std::string asOption(const std::string& err, bool period_given) {
  std::string field = err.substr(0, err.find(':'));
  std::string rest = err.substr(field.size());
  if (field == "frequency_hz") field = period_given ? "period" : "frequency";
  if (field == "frequency_end_hz") field = "frequency-end";
  if (field == "frequency" && period_given) {
    rest += " (--period is 1/frequency)";
    field = "period";
  }
  return "--" + field + rest;
}

/// A finite decimal number (runtime::parseNumber's notation) satisfying ok; otherwise
/// UsageError "name: must be <what> (got 'text')".
double number(const char* name, const std::string& text, const char* what,
              bool (*ok)(double) = [](double) { return true; }) {
  double v = 0.0;
  try {
    v = runtime::parseNumber(name, text, -DBL_MAX, DBL_MAX);
  } catch (const runtime::UsageError&) {
    throw runtime::UsageError(std::string(name) + ": must be " + what + " (got '" + text + "')");
  }
  if (!ok(v)) throw runtime::UsageError(std::string(name) + ": must be " + what + " (got '" + text + "')");
  return v;
}
bool nonNegative(double v) { return v >= 0.0; }
bool positive(double v) { return v > 0.0; }

runtime::BoundedExit runInject(const Global& g, const InjectArgs& a) {
  ::uvms::DisturbanceRequest req;
  req.vehicle_id(vehicleOf(a.vehicle_id));
  req.op(::uvms::DISTURBANCE_ADD);
  int axis = 0;
  if (!sim::parseAxis(a.axis, axis))
    return usage("--axis: must be one of x, z, pitch, link (got '" + a.axis + "')");
  req.axis(static_cast<std::uint32_t>(axis));
  sim::DisturbanceShape shape;
  if (!sim::parseShape(a.shape, shape))
    return usage("--shape: must be one of step, sine, square, ramp, pulse, noise, chirp (got '" +
                 a.shape + "')");
  req.shape(disturbance::shapeToIdl(shape));
  // An option the shape does not use would be silently ignored: refused instead.
  using S = sim::DisturbanceShape;
  const bool periodic = shape == S::kSine || shape == S::kSquare;
  const struct {
    const char* name;
    const std::string& text;
    bool used;
    const char* shapes;
  } uses[] = {{"--frequency", a.frequency, periodic || shape == S::kPulse || shape == S::kChirp, "sine, square, pulse, chirp"},
              {"--period", a.period, periodic || shape == S::kPulse || shape == S::kChirp, "sine, square, pulse, chirp"},
              {"--frequency-end", a.frequency_end, shape == S::kChirp, "chirp"},
              {"--phase", a.phase, periodic || shape == S::kChirp, "sine, square, chirp"},
              {"--width", a.width, shape == S::kPulse, "pulse"},
              {"--seed", a.seed, shape == S::kNoise, "noise"}};
  for (const auto& u : uses)
    if (!u.text.empty() && !u.used)
      return usage(std::string(u.name) + ": not used by " + a.shape + " (only by " + u.shapes + ")");
  req.amplitude(number("--amplitude", a.amplitude, "a finite decimal number [N or N m]"));
  if (!a.frequency.empty() && !a.period.empty())
    return usage("--frequency and --period: give one of them, not both");
  if (!a.frequency.empty()) req.frequency_hz(number("--frequency", a.frequency, "a finite decimal number >= 0 [Hz]", nonNegative));
  if (!a.period.empty()) req.frequency_hz(1.0 / number("--period", a.period, "a finite decimal number > 0 [s]", positive));
  if (!a.frequency_end.empty())
    req.frequency_end_hz(number("--frequency-end", a.frequency_end, "a finite decimal number >= 0 [Hz]", nonNegative));
  if (periodic && a.frequency.empty() && a.period.empty())
    return usage("--frequency or --period: required for " + a.shape);
  req.phase(a.phase.empty() ? 0.0 : number("--phase", a.phase, "a finite decimal number [rad]"));
  req.offset(a.offset.empty() ? 0.0 : number("--offset", a.offset, "a finite decimal number [N or N m]"));
  if (a.start.empty() || a.start == "now") {
    req.start(-1.0);
  } else {
    req.start(number("--start", a.start, "'now' or a simulation time in [0, 1e9) [s]",
                     [](double v) { return v >= 0.0 && v < 1e9; }));
  }
  req.duration(a.duration.empty() ? 0.0  // until cleared
                                  : number("--duration", a.duration, "a finite decimal number > 0 [s]; omit it for until cleared", positive));
  if (shape == S::kRamp && a.duration.empty())
    return usage("--duration: required for ramp (a finite number > 0 [s]: the slope is unbounded)");
  if (shape == S::kPulse && a.width.empty())
    return usage("--width: required for pulse (a finite number > 0 [s])");
  if (!a.width.empty()) req.width(number("--width", a.width, "a finite decimal number > 0 [s]", positive));
  req.seed(a.seed.empty() ? 0u : static_cast<std::uint32_t>(runtime::parseUnsigned("--seed", a.seed, 0, 0xffffffffULL)));
  const double timeout = timeoutOf(a.timeout);
  // Form and every range that does not depend on the injector, before any DDS traffic.
  const bool period_given = !a.period.empty();
  if (std::string err = disturbance::checkAdd(req, disturbance::DisturbanceLimits{}); !err.empty())
    return usage(asOption(err, period_given));
  return sendRequest(g, req, timeout, [&](const ::uvms::DisturbanceList& list) {
    disturbance::DisturbanceLimits limits;
    limits.max_amplitude = list.max_amplitude();
    limits.max_frequency_hz = list.max_frequency_hz();
    limits.max_entries = list.max_entries();
    if (std::string err = disturbance::checkAdd(req, limits); !err.empty())
      return usage(asOption(err, period_given) + " (limits of the running injector)");
    if (list.id().size() >= limits.max_entries)
      return usage("the injector holds " + std::to_string(list.id().size()) +
                   " disturbances, the most it takes (clear some first)");
    return kOk;
  });
}

// ---- clear ----

struct ClearArgs {
  std::string axis, id, timeout, vehicle_id;
  bool all = false;
};

runtime::BoundedExit runClear(const Global& g, const ClearArgs& a) {
  auto bad = [](const std::string& msg) {
    std::fprintf(stderr, "uvmsctl clear: %s\n", msg.c_str());
    return kUsage;
  };
  const int given = (a.axis.empty() ? 0 : 1) + (a.id.empty() ? 0 : 1) + (a.all ? 1 : 0);
  if (given != 1) return bad("give exactly one of --axis A, --id N, --all");
  ::uvms::DisturbanceRequest req;
  req.vehicle_id(vehicleOf(a.vehicle_id));
  if (!a.axis.empty()) {
    int axis = 0;
    if (!sim::parseAxis(a.axis, axis))
      return bad("--axis: must be one of x, z, pitch, link (got '" + a.axis + "')");
    req.op(::uvms::DISTURBANCE_CLEAR_AXIS);
    req.axis(static_cast<std::uint32_t>(axis));
  } else if (!a.id.empty()) {
    req.op(::uvms::DISTURBANCE_CLEAR_ID);
    req.disturbance_id(static_cast<std::uint32_t>(runtime::parseUnsigned("--id", a.id, 1, 0xffffffffULL)));
  } else {
    req.op(::uvms::DISTURBANCE_CLEAR_ALL);
  }
  const double timeout = timeoutOf(a.timeout);
  return sendRequest(g, req, timeout, nullptr);
}

// ---- list ----

struct ListArgs {
  bool json = false;
  std::string timeout, vehicle_id;
};

runtime::BoundedExit runList(const Global& g, const ListArgs& a) {
  const double timeout = timeoutOf(a.timeout);
  const std::uint32_t vehicle = vehicleOf(a.vehicle_id);
  const Deadline d(timeout);
  auto participant = makeParticipant(g, "list");
  runtime::Waker waker;
  runtime::Reader<::uvms::DisturbanceList> lists(*participant, runtime::kDisturbanceListTopic,
                                             {0, &waker, 8});
  ::uvms::DisturbanceList list;
  if (!latestList(lists, waker, vehicle, d, list)) return noAnswer(g, kInjector, timeout);
  const nlohmann::json j = toJson(list);  // the one conversion, shared with echo
  if (a.json) {
    std::printf("%s\n", j.dump().c_str());
    return kOk;
  }
  const auto& lim = j.at("limits");
  std::printf("%zu disturbance(s), revision %llu (limits: |amplitude| <= %g, frequency <= %g Hz, "
              "at most %u)\n",
              j.at("disturbances").size(), static_cast<unsigned long long>(list.revision()),
              lim.at("max_amplitude").get<double>(), lim.at("max_frequency_hz").get<double>(),
              lim.at("max_entries").get<unsigned>());
  if (!j.at("disturbances").empty())
    std::printf("%4s  %-20s %-6s %-7s %12s %10s %10s %10s\n", "id", "name", "axis", "shape",
                "amplitude", "freq_hz", "start_s", "duration");
  for (const auto& e : j.at("disturbances")) {
    const double dur = e.at("duration").get<double>();
    const std::string dur_text = dur > 0.0 ? std::to_string(dur) : "until cleared";
    std::printf("%4u  %-20s %-6s %-7s %12.6g %10.6g %10.6g %10s\n", e.at("id").get<unsigned>(),
                e.at("name").get<std::string>().c_str(), e.at("axis").get<std::string>().c_str(),
                e.at("shape").get<std::string>().c_str(), e.at("amplitude").get<double>(),
                e.at("frequency_hz").get<double>(), e.at("start").get<double>(), dur_text.c_str());
  }
  return kOk;
}

}  // namespace

Command addInjectCommand(CLI::App& app) {
  auto a = std::make_shared<InjectArgs>();
  CLI::App* sub = app.add_subcommand(
      "inject", "add a disturbance on an axis (acknowledged by the disturbance injector)");
  sub->add_option("--axis", a->axis, "x|z|pitch|link")->required();
  sub->add_option("--shape", a->shape, "step|sine|square|ramp|pulse|noise|chirp (uvmsctl help shapes)")->required();
  sub->add_option("--amplitude", a->amplitude,
                  "[N or N m]; ramp: slope [unit/s]; noise: standard deviation")
      ->required();
  sub->add_option("--frequency", a->frequency, "[Hz] (sine, square, pulse; chirp: at the start)");
  sub->add_option("--period", a->period, "[s], instead of --frequency");
  sub->add_option("--frequency-end", a->frequency_end, "[Hz] chirp: frequency at the end of --duration");
  sub->add_option("--phase", a->phase, "[rad] (sine, square; default 0)");
  sub->add_option("--offset", a->offset, "constant added [N or N m] (default 0)");
  sub->add_option("--start", a->start, "'now' (default) or a simulation time [s]");
  sub->add_option("--duration", a->duration, "[s] (default: until cleared)");
  sub->add_option("--width", a->width, "pulse width [s] (pulse)");
  sub->add_option("--seed", a->seed, "noise seed (default 0; same seed, same noise)");
  addTimeout(sub, a->timeout);
  addVehicle(sub, a->vehicle_id);
  return Command{sub, [a](const Global& g) { return runInject(g, *a); }};
}

Command addClearCommand(CLI::App& app) {
  auto a = std::make_shared<ClearArgs>();
  CLI::App* sub = app.add_subcommand("clear", "remove disturbances (--axis A | --id N | --all)");
  sub->add_option("--axis", a->axis, "every disturbance on x|z|pitch|link");
  sub->add_option("--id", a->id, "the disturbance with this id (see list)");
  sub->add_flag("--all", a->all, "every disturbance");
  addTimeout(sub, a->timeout);
  addVehicle(sub, a->vehicle_id);
  return Command{sub, [a](const Global& g) { return runClear(g, *a); }};
}

Command addListCommand(CLI::App& app) {
  auto a = std::make_shared<ListArgs>();
  CLI::App* sub = app.add_subcommand("list", "the injector's disturbances with their ids");
  sub->add_flag("--json", a->json, "one JSON object");
  addTimeout(sub, a->timeout);
  addVehicle(sub, a->vehicle_id);
  return Command{sub, [a](const Global& g) { return runList(g, *a); }};
}

}  // namespace uvms::ctl
