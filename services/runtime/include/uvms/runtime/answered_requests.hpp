#pragma once
/// @file The acks a request-handling service has sent, by (requester, request_id): a
/// requester that retries because its ack was lost (acks are VOLATILE) gets the same ack
/// again, and the request is not applied twice. Shared by the disturbance injector and
/// the supervisor.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>

#include "uvms.h"

namespace uvms::runtime {

class AnsweredRequests {
 public:
  /// Retries come within seconds: the oldest answers beyond this many are forgotten.
  static constexpr std::size_t kCapacity = 256;

  /// The ack sent for this request, or null if it was never answered (or forgotten).
  const ::uvms::RequestAck* find(const std::string& requester, std::uint64_t request_id) const {
    const auto it = acks_.find({requester, request_id});
    return it == acks_.end() ? nullptr : &it->second;
  }
  void remember(const std::string& requester, std::uint64_t request_id,
                const ::uvms::RequestAck& ack) {
    Key key{requester, request_id};
    if (acks_.insert_or_assign(key, ack).second) order_.push_back(std::move(key));
    if (order_.size() > kCapacity) {
      acks_.erase(order_.front());
      order_.pop_front();
    }
  }
  std::size_t size() const { return acks_.size(); }

 private:
  using Key = std::pair<std::string, std::uint64_t>;
  std::map<Key, ::uvms::RequestAck> acks_;
  std::deque<Key> order_;
};

}  // namespace uvms::runtime
