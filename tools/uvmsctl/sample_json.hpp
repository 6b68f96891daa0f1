#pragma once
/// @file Every topic type as JSON (field names as in idl/uvms.idl), and the table of topics
/// `uvmsctl echo` can read. One place, so echo and the docs agree with the IDL.
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/topics.hpp>

namespace uvms::ctl {

nlohmann::json toJson(const ::uvms::PlantState& s);
nlohmann::json toJson(const ::uvms::Reference& s);
nlohmann::json toJson(const ::uvms::DisturbanceApplied& s);
nlohmann::json toJson(const ::uvms::Compensation& s);
nlohmann::json toJson(const ::uvms::ActuatorCommand& s);
nlohmann::json toJson(const ::uvms::SupervisorStatus& s);
nlohmann::json toJson(const ::uvms::ModeRequest& s);
nlohmann::json toJson(const ::uvms::DisturbanceRequest& s);
nlohmann::json toJson(const ::uvms::RequestAck& s);
nlohmann::json toJson(const ::uvms::LoopStats& s);
nlohmann::json toJson(const ::uvms::Heartbeat& s);
nlohmann::json toJson(const ::uvms::DisturbanceList& s);
nlohmann::json toJson(const ::uvms::HealthStatus& s);
/// Seconds since a CLOCK_REALTIME stamp [ns] (the health's wall_time_ns).
double ageSeconds(std::uint64_t wall_ns);

/// A reader on one topic that hands every sample over as JSON.
class JsonTap {
 public:
  virtual ~JsonTap() = default;
  /// Pops the oldest sample; false if none queued.
  virtual bool pop(nlohmann::json& out) = 0;
  virtual std::size_t queued() const = 0;
};

struct EchoTopic {
  const runtime::TopicSpec* spec;
  std::function<std::unique_ptr<JsonTap>(runtime::Participant&, runtime::Waker&)> open;
};

/// Every product topic (topics.hpp), in the order of docs/topics.md.
const std::vector<EchoTopic>& echoTopics();

}  // namespace uvms::ctl
