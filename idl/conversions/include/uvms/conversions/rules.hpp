#pragma once
/// @file The rule set of each IDL type a control service reads: what makes a sample
/// unusable whatever the reader's state (non-finite values, enum values that do not exist).
/// The reader adds its own step window (runtime::StepInput). A refused sample changes
/// nothing and is counted by reason.
#include <optional>

#include <uvms/runtime/inputs.hpp>

#include "uvms.h"

namespace uvms::conversions {

using runtime::Reject;

std::optional<Reject> check(const ::uvms::PlantState& s);
std::optional<Reject> check(const ::uvms::Reference& s);
std::optional<Reject> check(const ::uvms::Compensation& s);
std::optional<Reject> check(const ::uvms::ActuatorCommand& s);
std::optional<Reject> check(const ::uvms::DisturbanceApplied& s);
std::optional<Reject> check(const ::uvms::SupervisorStatus& s);

/// check() of T as a runtime rule set.
template <class T>
runtime::Rules<T> rules() {
  return [](const T& s) { return check(s); };
}

}  // namespace uvms::conversions
