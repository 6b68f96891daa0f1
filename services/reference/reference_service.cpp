#include "reference_service.hpp"

#include <uvms/dds/conversions.hpp>

namespace uvms::services {

ReferenceService::ReferenceService(const Options& options, std::uint64_t lookahead,
                                   int settle_ms, const sim::Scenario& scenario,
                                   dds::Participant& participant, dds::Waker& waker)
    : options_(options),
      scenario_(scenario),
      writer_(participant, dds::kReferenceTopic),
      loop_(options, scenario, participant, waker, "reference", dds::kReferenceTopic.name,
            lookahead, settle_ms) {}

void ReferenceService::publish(std::uint64_t k) {
  // t_k = k dt exactly as the in-process runner computes it, so the values match bitwise.
  const double t = static_cast<double>(k) * scenario_.dt;
  scenario_.reference.evaluate(t, r_);
  dds::to_idl(r_, dds::Stamp{options_.vehicle_id, k, t}, msg_);
  writer_.write(msg_);
}

int ReferenceService::run() {
  AheadPublisher::Hooks hooks;
  hooks.publish = [this](std::uint64_t k) { publish(k); };
  hooks.matched = [this] { return writer_.matched(); };
  hooks.stats = [this](nlohmann::json& j) {
    j["write_failures"] = writer_.failures();
    j["write_retries"] = writer_.retries();
  };
  return loop_.run(hooks);
}

}  // namespace uvms::services
