#include <uvms/runtime/parse.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace uvms::runtime {

std::uint64_t parseUnsigned(const std::string& name, const std::string& text, std::uint64_t min,
                            std::uint64_t max) {
  const std::string allowed =
      "must be a whole number " + std::to_string(min) + ".." + std::to_string(max);
  if (text.empty() || text.size() > 20 || text.find_first_not_of("0123456789") != std::string::npos)
    throw UsageError(name + ": " + allowed + " (got '" + text + "')");
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
  if (errno == ERANGE || v < min || v > max) throw UsageError(name + ": " + allowed + " (got " + text + ")");
  return v;
}

double parseNumber(const std::string& name, const std::string& text, double min, double max,
                   bool min_open) {
  char lo[32], hi[32];
  std::snprintf(lo, sizeof lo, "%g", min);
  std::snprintf(hi, sizeof hi, "%g", max);
  const std::string allowed = std::string("must be a decimal number in ") + (min_open ? "(" : "[") +
                              lo + ", " + hi + "]";
  // Decimal notation only: no hex, inf or nan, nothing after the number.
  const bool chars_ok = !text.empty() && text.find_first_not_of("0123456789.eE+-") == std::string::npos &&
                        text.find_first_of("0123456789") != std::string::npos;
  char* end = nullptr;
  errno = 0;
  const double v = chars_ok ? std::strtod(text.c_str(), &end) : 0.0;
  if (!chars_ok || end == nullptr || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw UsageError(name + ": " + allowed + " (got '" + text + "')");
  if (v > max || v < min || (min_open && v == min))
    throw UsageError(name + ": " + allowed + " (got " + text + ")");
  return v;
}

std::optional<std::uint32_t> domainFromEnvironment() {
  const char* env = std::getenv("UVMS_DDS_DOMAIN");
  if (env == nullptr || *env == '\0') return std::nullopt;
  return static_cast<std::uint32_t>(parseUnsigned("UVMS_DDS_DOMAIN", env, 0, kMaxDomain));
}

}  // namespace uvms::runtime
