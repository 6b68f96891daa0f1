#pragma once
/// @file The strict parsers of every option and environment variable (no DDS, so the
/// launcher uses them too): a value is a whole decimal string within its range, and anything
/// else is one line naming the option, what is allowed and what was given.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace uvms::runtime {

/// Bad argument, environment or configuration: what() is one line naming it.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Largest DDS domain id the RTPS port formula allows with the default port parameters.
inline constexpr std::uint32_t kMaxDomain = 232;

/// Decimal digits only, the whole string, within [min, max]. Throws UsageError
/// "<name>: must be a whole number min..max (got '<text>')".
std::uint64_t parseUnsigned(const std::string& name, const std::string& text, std::uint64_t min,
                            std::uint64_t max);
/// Decimal notation only (digits, one '.', an exponent), finite, within [min, max]
/// (min excluded when min_open).
double parseNumber(const std::string& name, const std::string& text, double min, double max,
                   bool min_open = false);
/// $UVMS_DDS_DOMAIN when set and not empty (0..kMaxDomain, else UsageError).
std::optional<std::uint32_t> domainFromEnvironment();

}  // namespace uvms::runtime
