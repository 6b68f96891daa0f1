#include <uvms/runtime/inputs.hpp>

namespace uvms::runtime {

const char* rejectName(Reject reason) {
  switch (reason) {
    case Reject::kNonFinite: return "non_finite";
    case Reject::kOutOfRange: return "out_of_range";
    case Reject::kOutOfWindow: return "out_of_window";
    case Reject::kStale: return "stale";
    case Reject::kDuplicate: return "duplicate";
    case Reject::kNotMonotone: return "not_monotone";
    case Reject::kWrongVehicle: return "wrong_vehicle";
    case Reject::kCount: break;
  }
  return "unknown";
}

std::uint64_t Rejections::total() const {
  std::uint64_t t = 0;
  for (const auto v : n_) t += v;
  return t;
}

nlohmann::json Rejections::json() const {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t i = 0; i < n_.size(); ++i)
    if (n_[i] > 0) j[rejectName(static_cast<Reject>(i))] = n_[i];
  return j;
}

nlohmann::json InputBase::json() const {
  return {{"received", received_}, {"accepted", accepted_}, {"rejected", rejected_.json()}};
}

}  // namespace uvms::runtime
