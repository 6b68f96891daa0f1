// uvmsctl inject | clear | list: DisturbanceRequests to the disturbance injector, each
// succeeding only on its RequestAck, and the injector's DisturbanceList (transient-local).
// Input is checked twice before anything is written: its form without DDS (exit 2 at once),
// then its ranges against the limits the running injector publishes (the same checkAdd the
// injector runs on every request, whoever sends it).
#include <chrono>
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

constexpr const char* kNoInjector = "no disturbance injector answered within %g s\n";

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

/// Parses a finite number; false (and nothing set) otherwise.
bool parseNumber(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == nullptr || *end != '\0' || !std::isfinite(v)) return false;
  out = v;
  return true;
}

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
int sendRequest(const Global& g, ::uvms::DisturbanceRequest& req, double timeout,
                const std::function<int(const ::uvms::DisturbanceList&)>& precheck) {
  const Deadline d(timeout);
  auto participant = makeParticipant(g, "disturbance");
  runtime::Waker waker;
  runtime::Reader<::uvms::DisturbanceList> lists(*participant, runtime::kDisturbanceListTopic,
                                             {0, &waker, 8});
  runtime::Reader<::uvms::RequestAck> acks(*participant, runtime::kRequestAckTopic, {16, &waker});
  runtime::Writer<::uvms::DisturbanceRequest> writer(*participant, runtime::kDisturbanceRequestTopic);
  ::uvms::DisturbanceList list;
  if (!latestList(lists, waker, req.vehicle_id(), d, list)) {
    std::printf(kNoInjector, timeout);
    return kNoAnswer;
  }
  if (precheck) {
    const int rc = precheck(list);
    if (rc != kOk) return rc;
  }
  // Requests and acks are volatile: both directions matched before writing.
  if (!writer.waitForMatched(1, d.left()) || !acks.waitForMatched(1, d.left())) {
    std::printf(kNoInjector, timeout);
    return kNoAnswer;
  }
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
  std::printf(kNoInjector, timeout);
  return kNoAnswer;
}

// ---- inject ----

struct InjectArgs {
  std::string axis;
  std::string shape;
  std::string amplitude, frequency, period, phase = "0", offset = "0", start = "now", duration, width;
  std::uint32_t seed = 0;
  double timeout = 5.0;
  std::uint32_t vehicle_id = 0;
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
  if (field == "frequency" && period_given) {
    rest += " (--period is 1/frequency)";
    field = "period";
  }
  return "--" + field + rest;
}

int runInject(const Global& g, const InjectArgs& a) {
  ::uvms::DisturbanceRequest req;
  req.vehicle_id(a.vehicle_id);
  req.op(::uvms::DISTURBANCE_ADD);
  int axis = 0;
  if (!sim::parseAxis(a.axis, axis))
    return usage("--axis: must be one of x, z, pitch, link (got '" + a.axis + "')");
  req.axis(static_cast<std::uint32_t>(axis));
  sim::DisturbanceShape shape;
  if (!sim::parseShape(a.shape, shape))
    return usage("--shape: must be one of step, sine, square, ramp, pulse, noise (got '" +
                 a.shape + "')");
  req.shape(disturbance::shapeToIdl(shape));
  double v = 0.0;
  if (!parseNumber(a.amplitude, v))
    return usage("--amplitude: must be a finite number [N or N m] (got '" + a.amplitude + "')");
  req.amplitude(v);
  if (!a.frequency.empty() && !a.period.empty())
    return usage("--frequency and --period: give one of them, not both");
  if (!a.frequency.empty()) {
    if (!parseNumber(a.frequency, v) || v < 0.0)
      return usage("--frequency: must be a finite number >= 0 [Hz] (got '" + a.frequency + "')");
    req.frequency_hz(v);
  } else if (!a.period.empty()) {
    if (!parseNumber(a.period, v) || v <= 0.0)
      return usage("--period: must be a finite number > 0 [s] (got '" + a.period + "')");
    req.frequency_hz(1.0 / v);
  }
  const bool periodic = shape == sim::DisturbanceShape::kSine ||
                        shape == sim::DisturbanceShape::kSquare;
  if (periodic && a.frequency.empty() && a.period.empty())
    return usage("--frequency or --period: required for " + a.shape);
  if (!parseNumber(a.phase, v)) return usage("--phase: must be a finite number [rad] (got '" + a.phase + "')");
  req.phase(v);
  if (!parseNumber(a.offset, v))
    return usage("--offset: must be a finite number [N or N m] (got '" + a.offset + "')");
  req.offset(v);
  if (a.start == "now") {
    req.start(-1.0);
  } else if (!parseNumber(a.start, v) || v < 0.0 || v >= 1e9) {
    return usage("--start: must be 'now' or a simulation time in [0, 1e9) [s] (got '" + a.start + "')");
  } else {
    req.start(v);
  }
  if (a.duration.empty()) {
    req.duration(0.0);  // until cleared
  } else if (!parseNumber(a.duration, v) || v <= 0.0) {
    return usage("--duration: must be a finite number > 0 [s]; omit it for until cleared (got '" +
                 a.duration + "')");
  } else {
    req.duration(v);
  }
  if (shape == sim::DisturbanceShape::kRamp && a.duration.empty())
    return usage("--duration: required for ramp (a finite number > 0 [s]: the slope is unbounded)");
  if (shape == sim::DisturbanceShape::kPulse && a.width.empty())
    return usage("--width: required for pulse (a finite number > 0 [s])");
  if (!a.width.empty()) {
    if (!parseNumber(a.width, v) || v <= 0.0)
      return usage("--width: must be a finite number > 0 [s] (got '" + a.width + "')");
    req.width(v);
  }
  req.seed(a.seed);
  try {
    checkTimeout(a.timeout);
  } catch (const std::exception& e) {
    return usage(e.what());
  }
  // Form and every range that does not depend on the injector, before any DDS traffic.
  const bool period_given = !a.period.empty();
  if (std::string err = disturbance::checkAdd(req, disturbance::DisturbanceLimits{}); !err.empty())
    return usage(asOption(err, period_given));
  return sendRequest(g, req, a.timeout, [&](const ::uvms::DisturbanceList& list) {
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
  std::string axis;
  std::int64_t id = -1;
  bool all = false;
  double timeout = 5.0;
  std::uint32_t vehicle_id = 0;
};

int runClear(const Global& g, const ClearArgs& a) {
  auto bad = [](const std::string& msg) {
    std::fprintf(stderr, "uvmsctl clear: %s\n", msg.c_str());
    return kUsage;
  };
  const int given = (a.axis.empty() ? 0 : 1) + (a.id >= 0 ? 1 : 0) + (a.all ? 1 : 0);
  if (given != 1) return bad("give exactly one of --axis A, --id N, --all");
  ::uvms::DisturbanceRequest req;
  req.vehicle_id(a.vehicle_id);
  if (!a.axis.empty()) {
    int axis = 0;
    if (!sim::parseAxis(a.axis, axis))
      return bad("--axis: must be one of x, z, pitch, link (got '" + a.axis + "')");
    req.op(::uvms::DISTURBANCE_CLEAR_AXIS);
    req.axis(static_cast<std::uint32_t>(axis));
  } else if (a.id >= 0) {
    if (a.id == 0 || a.id > 0xffffffffLL)
      return bad("--id: must be an id from 'uvmsctl list' (1..4294967295) (got " +
                 std::to_string(a.id) + ")");
    req.op(::uvms::DISTURBANCE_CLEAR_ID);
    req.disturbance_id(static_cast<std::uint32_t>(a.id));
  } else {
    req.op(::uvms::DISTURBANCE_CLEAR_ALL);
  }
  try {
    checkTimeout(a.timeout);
  } catch (const std::exception& e) {
    return bad(e.what());
  }
  return sendRequest(g, req, a.timeout, nullptr);
}

// ---- list ----

struct ListArgs {
  bool json = false;
  double timeout = 3.0;
  std::uint32_t vehicle_id = 0;
};

int runList(const Global& g, const ListArgs& a) {
  try {
    checkTimeout(a.timeout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uvmsctl list: %s\n", e.what());
    return kUsage;
  }
  const Deadline d(a.timeout);
  auto participant = makeParticipant(g, "list");
  runtime::Waker waker;
  runtime::Reader<::uvms::DisturbanceList> lists(*participant, runtime::kDisturbanceListTopic,
                                             {0, &waker, 8});
  ::uvms::DisturbanceList list;
  if (!latestList(lists, waker, a.vehicle_id, d, list)) {
    std::printf(kNoInjector, a.timeout);
    return kNoAnswer;
  }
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
  sub->add_option("--shape", a->shape, "step|sine|square|ramp|pulse|noise")->required();
  sub->add_option("--amplitude", a->amplitude,
                  "[N or N m]; ramp: slope [unit/s]; noise: standard deviation")
      ->required();
  sub->add_option("--frequency", a->frequency, "[Hz] (sine, square, pulse)");
  sub->add_option("--period", a->period, "[s], instead of --frequency");
  sub->add_option("--phase", a->phase, "[rad] (sine, square; default 0)");
  sub->add_option("--offset", a->offset, "constant added [N or N m] (default 0)");
  sub->add_option("--start", a->start, "'now' (default) or a simulation time [s]");
  sub->add_option("--duration", a->duration, "[s] (default: until cleared)");
  sub->add_option("--width", a->width, "pulse width [s] (pulse)");
  sub->add_option("--seed", a->seed, "noise seed (default 0; same seed, same noise)");
  sub->add_option("--timeout", a->timeout, "seconds to wait for the injector (default 5)");
  sub->add_option("--vehicle-id", a->vehicle_id, "vehicle addressed (default 0)");
  return Command{sub, [a](const Global& g) { return runInject(g, *a); }};
}

Command addClearCommand(CLI::App& app) {
  auto a = std::make_shared<ClearArgs>();
  CLI::App* sub = app.add_subcommand("clear", "remove disturbances (--axis A | --id N | --all)");
  sub->add_option("--axis", a->axis, "every disturbance on x|z|pitch|link");
  sub->add_option("--id", a->id, "the disturbance with this id (see list)");
  sub->add_flag("--all", a->all, "every disturbance");
  sub->add_option("--timeout", a->timeout, "seconds to wait for the injector (default 5)");
  sub->add_option("--vehicle-id", a->vehicle_id, "vehicle addressed (default 0)");
  return Command{sub, [a](const Global& g) { return runClear(g, *a); }};
}

Command addListCommand(CLI::App& app) {
  auto a = std::make_shared<ListArgs>();
  CLI::App* sub = app.add_subcommand("list", "the injector's disturbances with their ids");
  sub->add_flag("--json", a->json, "one JSON object");
  sub->add_option("--timeout", a->timeout, "seconds to wait for the injector (default 3)");
  sub->add_option("--vehicle-id", a->vehicle_id, "vehicle (default 0)");
  return Command{sub, [a](const Global& g) { return runList(g, *a); }};
}

}  // namespace uvms::ctl
