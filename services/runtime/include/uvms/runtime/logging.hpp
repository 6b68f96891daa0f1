#pragma once
/// @file Logging of every uvms-rmpf process: spdlog with the program's name and, in a
/// process serving several vehicles, the vehicle a line is about ("[mpc v3] ...").
#include <string>

namespace uvms::runtime {

/// Sets the default logger: level `level` if not empty, else $UVMS_LOG_LEVEL, else
/// `fallback`. Allowed: trace, debug, info, warn, error, critical, off; anything else
/// throws UsageError naming where it came from.
void setupLogging(const std::string& program, const std::string& level,
                  const std::string& fallback = "info");

/// Tags the calling thread's log lines with this text after the program name (" v3"); null
/// clears it. The pointer must stay valid while set (a vehicle's own string).
void setLogTag(const char* tag);

/// Sets the tag for a scope and restores the previous one.
class LogTagScope {
 public:
  explicit LogTagScope(const char* tag);
  ~LogTagScope();
  LogTagScope(const LogTagScope&) = delete;
  LogTagScope& operator=(const LogTagScope&) = delete;

 private:
  const char* previous_;
};

}  // namespace uvms::runtime
