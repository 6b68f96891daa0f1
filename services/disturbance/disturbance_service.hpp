#pragma once
/// @file The disturbance injector: DisturbanceApplied(k) from a uvms::sim::DisturbanceSchedule
/// (the scenario's `disturbances` plus runtime DisturbanceRequests), published ahead of the
/// plant like the reference. Every request gets a RequestAck; the schedule and the limits are
/// republished (DisturbanceList, transient-local) after every change, including the removal
/// of a disturbance whose window has closed.
#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include <uvms/dds/answered_requests.hpp>
#include <uvms/services/kit.hpp>
#include <uvms/sim/disturbance.hpp>

#include "request_check.hpp"

namespace uvms::services {

struct DisturbanceServiceOptions {
  std::uint64_t lookahead = 8;
  int settle_ms = 250;
  /// Largest |amplitude| and |offset| a request may ask for [N or N m].
  double max_amplitude = 1e4;
};

class DisturbanceService {
 public:
  DisturbanceService(const Options& options, const DisturbanceServiceOptions& dist_options,
                     const sim::Scenario& scenario, dds::Participant& participant,
                     dds::Waker& waker);
  int run();

 private:
  void publish(std::uint64_t k);
  void handleRequests();
  /// Applies one request; false (and nothing changed) with reason when it is invalid.
  bool apply(const ::uvms::DisturbanceRequest& req, std::string& reason, std::uint32_t& id);
  void forgetCleared();
  /// Drops the disturbances that can no longer act (window closed before the next step to
  /// publish) and republishes the list, so `list` shows what is active or still to come and
  /// the bounded list does not fill with history.
  void removeEnded();
  /// Writes the current schedule and limits to the DisturbanceList topic.
  void publishList();

  const Options& options_;
  DisturbanceServiceOptions dist_options_;
  sim::Scenario scenario_;
  sim::DisturbanceSchedule schedule_;
  std::map<std::uint32_t, std::string> ids_;  ///< numeric id (acks, CLEAR_ID) -> schedule id
  std::uint32_t next_id_ = 1;
  dds::Writer<::uvms::DisturbanceApplied> writer_;
  dds::Reader<::uvms::DisturbanceRequest> request_reader_;
  dds::Writer<::uvms::RequestAck> ack_writer_;
  dds::Writer<::uvms::DisturbanceList> list_writer_;
  DisturbanceLimits limits_;
  std::uint64_t revision_ = 0;
  AheadPublisher loop_;
  ::uvms::DisturbanceApplied msg_;
  dds::AnsweredRequests answered_;  ///< a retried request gets its ack again
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t ended_ = 0;  ///< disturbances removed because their window closed
};

}  // namespace uvms::services
