#pragma once
/// @file The reference generator: Reference(k) from the scenario's trajectory (uvms::sim),
/// published ahead of the plant (docs/architecture.md, lockstep protocol).
#include <cstdint>

#include <uvms/services/kit.hpp>

namespace uvms::services {

class ReferenceService {
 public:
  ReferenceService(const Options& options, std::uint64_t lookahead, int settle_ms,
                   const sim::Scenario& scenario, dds::Participant& participant,
                   dds::Waker& waker);
  int run();

 private:
  void publish(std::uint64_t k);

  const Options& options_;
  sim::Scenario scenario_;
  dds::Writer<::uvms::Reference> writer_;
  AheadPublisher loop_;
  control::Reference r_;
  ::uvms::Reference msg_;
};

}  // namespace uvms::services
