#include <uvms/runtime/logging.hpp>

#include <cstdlib>
#include <ctime>
#include <memory>

#include <spdlog/pattern_formatter.h>
#include <spdlog/spdlog.h>

#include <uvms/runtime/options.hpp>

namespace uvms::runtime {

namespace {
thread_local const char* t_tag = nullptr;

// %* of the pattern: the thread's vehicle tag, empty in a process that serves one vehicle.
class TagFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg&, const std::tm&, spdlog::memory_buf_t& dest) override {
    if (t_tag == nullptr) return;
    const std::string_view tag(t_tag);
    dest.append(tag.data(), tag.data() + tag.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override { return std::make_unique<TagFlag>(); }
};
}  // namespace

void setLogTag(const char* tag) { t_tag = tag; }

LogTagScope::LogTagScope(const char* tag) : previous_(t_tag) { t_tag = tag; }
LogTagScope::~LogTagScope() { t_tag = previous_; }

void setupLogging(const std::string& program, const std::string& level, const std::string& fallback) {
  std::string name = level;
  std::string source = "--log-level";
  if (name.empty()) {
    const char* env = std::getenv("UVMS_LOG_LEVEL");
    if (env != nullptr && *env != '\0') {
      name = env;
      source = "UVMS_LOG_LEVEL";
    } else {
      name = fallback;
    }
  }
  const auto parsed = spdlog::level::from_str(name);
  // from_str maps unknown names to "off"; only accept "off" when asked for.
  if (parsed == spdlog::level::off && name != "off")
    throw UsageError(source + ": '" + name +
                     "' is not a log level (allowed: trace, debug, info, warn, error, critical, off)");
  spdlog::set_level(parsed);
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<TagFlag>('*').set_pattern("[%H:%M:%S.%e] [" + program + "%*] [%^%l%$] %v");
  spdlog::set_formatter(std::move(formatter));
}

}  // namespace uvms::runtime
