// uvmsctl topics | echo | record: watch the running system with DDS discovery and readers.
//  - topics: every endpoint discovered (Fast DDS builtin discovery, DomainParticipantListener
//    on_publisher/subscriber_discovery), grouped by topic: type, writers, readers, QoS.
//  - echo: one product topic's samples, one line each (key=value or JSON).
//  - record: the launcher's CSV format (uvms_recording's StepJoiner + uvms::io::CsvWriter).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <nlohmann/json.hpp>

#include <uvms/app/config.hpp>
#include <uvms/app/io.hpp>
#include <uvms/runtime/signals.hpp>
#include <uvms/recording/recorder.hpp>
#include <uvms/runtime/qos.hpp>

#include "sample_json.hpp"
#include "uvmsTypeObject.h"
#include "uvmsctl.hpp"

namespace uvms::ctl {

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

// ---- topics ----

std::string prefixOf(const rtps::GUID_t& guid) {
  std::ostringstream os;
  os << guid.guidPrefix;
  return os.str();
}

template <class Qos>
json qosJson(const Qos& q) {
  json j;
  j["reliability"] = q.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS ? "RELIABLE" : "BEST_EFFORT";
  switch (q.m_durability.kind) {
    case fdds::VOLATILE_DURABILITY_QOS: j["durability"] = "VOLATILE"; break;
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS: j["durability"] = "TRANSIENT_LOCAL"; break;
    case fdds::TRANSIENT_DURABILITY_QOS: j["durability"] = "TRANSIENT"; break;
    default: j["durability"] = "PERSISTENT"; break;
  }
  const auto& lv = q.m_liveliness;
  j["liveliness"] = lv.kind == fdds::AUTOMATIC_LIVELINESS_QOS ? "AUTOMATIC"
                    : lv.kind == fdds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS ? "MANUAL_BY_PARTICIPANT"
                                                                            : "MANUAL_BY_TOPIC";
  const auto seconds = [](const eprosima::fastrtps::Duration_t& d) {
    return static_cast<double>(d.seconds) + static_cast<double>(d.nanosec) * 1e-9;
  };
  if (lv.lease_duration != eprosima::fastrtps::c_TimeInfinite)
    j["lease_duration_s"] = seconds(lv.lease_duration);
  if (q.m_deadline.period != eprosima::fastrtps::c_TimeInfinite)
    j["deadline_s"] = seconds(q.m_deadline.period);
  j["ownership"] = q.m_ownership.kind == fdds::EXCLUSIVE_OWNERSHIP_QOS ? "EXCLUSIVE" : "SHARED";
  return j;
}

/// Discovery listener: only stores (under its mutex) what discovery reports.
class DiscoveryListener final : public fdds::DomainParticipantListener {
 public:
  struct Endpoint {
    std::string topic, type, prefix;
    json qos;
  };
  void on_participant_discovery(fdds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
        info.status == rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT)
      names_[prefixOf(info.info.m_guid)] = info.info.m_participantName.to_string();
  }
  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    store(writers_, info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER, info.info.guid(),
          info.info.topicName().to_string(), info.info.typeName().to_string(), qosJson(info.info.m_qos));
  }
  void on_subscriber_discovery(fdds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    store(readers_, info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER, info.info.guid(),
          info.info.topicName().to_string(), info.info.typeName().to_string(), qosJson(info.info.m_qos));
  }
  json snapshot() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::map<std::string, json> topics;
    auto add = [&](const std::map<std::string, Endpoint>& eps, const char* side) {
      for (const auto& [guid, e] : eps) {
        json& t = topics[e.topic];
        if (t.is_null()) t = {{"topic", e.topic}, {"type", e.type}, {"writers", json::array()},
                              {"readers", json::array()}};
        const auto name = names_.find(e.prefix);
        t[side].push_back({{"participant", name == names_.end() ? e.prefix : name->second},
                           {"guid", guid},
                           {"qos", e.qos}});
      }
    };
    add(writers_, "writers");
    add(readers_, "readers");
    json out = json::array();
    for (auto& [name, t] : topics) out.push_back(t);
    return out;
  }

 private:
  void store(std::map<std::string, Endpoint>& eps, bool removed, const rtps::GUID_t& guid,
             std::string topic, std::string type, json qos) {
    std::ostringstream os;
    os << guid;
    std::lock_guard<std::mutex> lock(mutex_);
    if (removed) {
      eps.erase(os.str());
      return;
    }
    eps[os.str()] = Endpoint{std::move(topic), std::move(type), prefixOf(guid), std::move(qos)};
  }

  mutable std::mutex mutex_;
  std::map<std::string, std::string> names_;
  std::map<std::string, Endpoint> writers_, readers_;
};

struct TopicsArgs {
  bool json_out = false;
  std::string wait;
};

std::string qosText(const json& q) {
  std::string s = q.at("reliability").get<std::string>() + " " + q.at("durability").get<std::string>();
  if (q.contains("deadline_s")) s += " deadline " + std::to_string(q.at("deadline_s").get<double>()) + " s";
  if (q.contains("lease_duration_s")) {
    std::ostringstream os;
    os << " lease " << q.at("lease_duration_s").get<double>() << " s";
    s += os.str();
  }
  return s;
}

int runTopics(const Global& g, const TopicsArgs& args) {
  struct {
    bool json_out;
    double wait;
  } a{args.json_out, args.wait.empty() ? 2.0 : runtime::parseNumber("--wait", args.wait, 0.0, 600.0, true)};
  const std::uint32_t domain = g.domain;
  runtime::loadQos(g.qos);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  factory->get_participant_qos_from_profile(runtime::kParticipantProfile, qos);
  qos.name("uvmsctl_topics");
  // With a participant listener, Fast DDS 2.9 builds a dynamic type from every discovered
  // TypeObject (on_type_discovery); for a type it has not registered itself it crashed on
  // DisturbanceList's sequence of structs. Registering ours first gives it the identifiers.
  registeruvmsTypes();
  DiscoveryListener listener;
  // The listener is given at creation: set later, it would miss the first discoveries.
  fdds::DomainParticipant* p = factory->create_participant(domain, qos, &listener, fdds::StatusMask::none());
  if (p == nullptr) {
    std::fprintf(stderr, "uvmsctl topics: cannot create a DDS participant on domain %u\n", domain);
    return kDdsError;
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(a.wait));
  p->set_listener(nullptr);
  const json topics = listener.snapshot();
  {
    runtime::TeardownWatchdog bound(runtime::kTeardownBound, topics.empty() ? kNoAnswer : kOk);
    factory->delete_participant(p);
  }
  if (topics.empty()) {
    std::printf("no DDS endpoint discovered within %g s on %s\n", a.wait, g.where().c_str());
    return kNoAnswer;
  }
  if (a.json_out) {
    std::printf("%s\n", json{{"domain", domain}, {"topics", topics}}.dump().c_str());
    return kOk;
  }
  for (const auto& t : topics) {
    std::printf("%s  [%s]\n", t.at("topic").get<std::string>().c_str(),
                t.at("type").get<std::string>().c_str());
    for (const char* side : {"writers", "readers"}) {
      std::printf("  %s (%zu):\n", side, t.at(side).size());
      for (const auto& e : t.at(side))
        std::printf("    %-24s %s\n", e.at("participant").get<std::string>().c_str(),
                    qosText(e.at("qos")).c_str());
    }
  }
  return kOk;
}

// ---- echo ----

struct EchoArgs {
  std::string topic, count, timeout;
  bool json_out = false;
};

std::string flat(const json& j) {
  std::string s;
  for (const auto& [k, v] : j.items()) {
    if (!s.empty()) s += ' ';
    s += k + "=" + (v.is_string() ? v.get<std::string>() : v.dump());
  }
  return s;
}

runtime::BoundedExit runEcho(const Global& g, const EchoArgs& a) {
  const EchoTopic* topic = nullptr;
  std::string names;
  for (const auto& t : echoTopics()) {
    names += (names.empty() ? "" : ", ") + std::string(t.spec->name);
    if (a.topic == t.spec->name) topic = &t;
  }
  if (topic == nullptr) {
    std::fprintf(stderr, "uvmsctl echo: TOPIC: '%s' is not a uvms topic (allowed: %s)\n",
                 a.topic.c_str(), names.c_str());
    return kUsage;
  }
  const long count = a.count.empty() ? 0 : static_cast<long>(runtime::parseUnsigned("--count", a.count, 0, 1000000000));
  const double timeout = timeoutOf(a.timeout);
  runtime::Waker waker;
  runtime::SignalWatcher signals([&waker] { waker.requestStop(); });  // Ctrl-C ends an open-ended echo cleanly
  auto participant = makeParticipant(g, "echo");
  auto tap = topic->open(*participant, waker);
  long printed = 0;
  auto last = Clock::now();
  const auto limit = std::chrono::duration<double>(timeout);
  json sample;
  while (!waker.stopRequested() && (count == 0 || printed < count)) {
    waker.waitFor(std::chrono::milliseconds(100), [&] { return tap->queued() > 0; });
    while ((count == 0 || printed < count) && tap->pop(sample)) {
      std::printf("%s\n", a.json_out ? sample.dump().c_str() : flat(sample).c_str());
      ++printed;
      last = Clock::now();
    }
    std::fflush(stdout);
    if (Clock::now() - last > limit) {
      std::printf("no sample on %s for %g s (%ld printed) on %s\n", a.topic.c_str(), timeout,
                  printed, g.where().c_str());
      return kNoAnswer;
    }
  }
  return kOk;
}

// ---- record ----

/// Forwards rows to the CSV, hands them to its temp file every 200 ms (so `tools/plot live`
/// can follow it) and, on a terminal only, shows progress about twice a second.
class ProgressSink final : public sim::SampleSink {
 public:
  ProgressSink(io::CsvWriter& inner, bool show) : inner_(inner), show_(show) {}
  void consume(const sim::Sample& s) override {
    inner_.consume(s);
    if (const auto now = Clock::now(); now - flushed_ >= std::chrono::milliseconds(200)) {
      flushed_ = now;
      inner_.flush();  // a failed write is kept by the writer and reported at commit
    }
    if (rows_ == 0) first_step_ = s.step;
    last_step_ = s.step;
    ++rows_;
    if (!show_) return;
    const auto now = Clock::now();
    if (rows_ == 1) {
      t0_ = s.t;
      wall0_ = now;
    }
    if (now - shown_ < std::chrono::milliseconds(500)) return;
    shown_ = now;
    const double wall = std::chrono::duration<double>(now - wall0_).count();
    std::fprintf(stderr, "\rrecording: t %8.3f s  rows %8ld  real-time factor %5.2f  mode %-4s",
                 s.t, rows_, wall > 0.0 ? (s.t - t0_) / wall : 0.0, sim::modeName(s.mode));
    std::fflush(stderr);
  }
  void done() const {
    if (show_ && rows_ > 0) std::fprintf(stderr, "\n");
  }
  long rows() const { return rows_; }
  long firstStep() const { return first_step_; }
  long lastStep() const { return last_step_; }

 private:
  io::CsvWriter& inner_;
  bool show_;
  long rows_ = 0, first_step_ = -1, last_step_ = -1;
  double t0_ = 0.0;
  Clock::time_point wall0_{}, shown_{}, flushed_{};
};

}  // namespace

runtime::BoundedExit record(const Global& g, const RecordArgs& a, runtime::Waker& waker, bool quiet) {
  auto bad = [](const std::string& m) {
    std::fprintf(stderr, "uvmsctl record: %s\n", m.c_str());
    return kUsage;
  };
  if (a.out.empty()) return bad("--out: required (FILE.csv)");
  const double duration = a.duration.empty() ? 0.0 : runtime::parseNumber("--duration", a.duration, 0.0, 86400.0);
  const double timeout = timeoutOf(a.timeout);
  if (a.clock != "realtime" && a.clock != "lockstep")
    return bad("--clock: must be realtime or lockstep (got '" + a.clock + "')");
  recording::RecorderOptions ro;
  ro.vehicle_id = vehicleOf(a.vehicle_id);
  ro.join.clock = a.clock == "lockstep" ? recording::Clock::kLockstep : recording::Clock::kRealtime;
  if (!a.scenario.empty()) {
    try {
      ro.join.final_step = uvms::config::loadScenarioFile(a.scenario).steps();
    } catch (const std::exception& e) {
      return bad(std::string("--scenario: ") + e.what());
    }
  } else if (ro.join.clock == recording::Clock::kLockstep) {
    return bad("--clock lockstep: needs --scenario FILE (the run's length)");
  }
  ro.duration = std::chrono::milliseconds(static_cast<long>(duration * 1000.0));
  ro.first_state_timeout = std::chrono::milliseconds(static_cast<long>(timeout * 1000.0));
  auto participant = makeParticipant(g, "record");
  io::CsvWriter csv(a.out);
  ProgressSink progress(csv, !quiet && ::isatty(2) == 1);
  recording::RecordResult r;
  {
    recording::Recorder recorder(*participant, waker, ro, progress);
    r = recorder.run();
  }
  progress.done();
  if (progress.rows() == 0) {
    if (r.no_state)
      std::printf("no plant state received within %g s on %s: nothing recorded (%s not written)\n",
                  timeout, g.where().c_str(), a.out.c_str());
    else
      std::printf("no row recorded in %.1f s: received %llu states, %llu references, %llu commands, "
                  "%llu compensations, %llu disturbances; %ld rows skipped (%s not written)\n",
                  r.wall_seconds, static_cast<unsigned long long>(r.received[0]),
                  static_cast<unsigned long long>(r.received[1]), static_cast<unsigned long long>(r.received[2]),
                  static_cast<unsigned long long>(r.received[3]), static_cast<unsigned long long>(r.received[4]),
                  r.join.skipped_rows, a.out.c_str());
    return kNoAnswer;  // the CsvWriter removes its temp file
  }
  csv.commit();
  if (quiet) return kOk;
  // The steps of the first and last rows written (what the file holds), not where the join began.
  std::printf("%ld rows (%ld incomplete) from step %ld to %ld in %.2f s into %s\n", progress.rows(),
              r.join.incomplete_rows, progress.firstStep(), progress.lastStep(), r.wall_seconds,
              a.out.c_str());
  return kOk;
}

namespace {

runtime::BoundedExit runRecord(const Global& g, const RecordArgs& a) {
  runtime::Waker waker;
  runtime::SignalWatcher signals([&waker] { waker.requestStop(); });  // Ctrl-C ends the recording and keeps what was joined
  return record(g, a, waker, false);
}

}  // namespace

Command addTopicsCommand(CLI::App& app) {
  auto a = std::make_shared<TopicsArgs>();
  CLI::App* sub = app.add_subcommand("topics", "every topic seen by discovery: type, writers, readers, QoS");
  sub->add_flag("--json", a->json_out, "one JSON object");
  sub->add_option("--wait", a->wait, "seconds of discovery before printing (default 2)");
  return Command{sub, [a](const Global& g) { return runTopics(g, *a); }};
}

Command addEchoCommand(CLI::App& app) {
  auto a = std::make_shared<EchoArgs>();
  CLI::App* sub = app.add_subcommand("echo", "print a topic's samples, one per line");
  sub->add_option("topic", a->topic, "topic name, e.g. uvms/plant/state")->required();
  sub->add_option("--count", a->count, "stop after N samples (default 0: until Ctrl-C)");
  sub->add_flag("--json", a->json_out, "one JSON object per line");
  addTimeout(sub, a->timeout);
  return Command{sub, [a](const Global& g) { return runEcho(g, *a); }};
}

Command addRecordCommand(CLI::App& app) {
  auto a = std::make_shared<RecordArgs>();
  CLI::App* sub = app.add_subcommand("record", "record the running loop into the launcher's CSV format");
  sub->add_option("--out", a->out, "CSV file (written atomically)")->required();
  sub->add_option("--duration", a->duration,
                  "wall seconds from the first plant state (default 0: until the run ends or Ctrl-C)");
  addTimeout(sub, a->timeout);
  sub->add_option("--clock", a->clock, "realtime (default) or lockstep join rules");
  sub->add_option("--scenario", a->scenario, "the run's scenario: stop at its final state");
  addVehicle(sub, a->vehicle_id);
  return Command{sub, [a](const Global& g) { return runRecord(g, *a); }};
}

}  // namespace uvms::ctl
