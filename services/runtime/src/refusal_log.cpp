#include <uvms/runtime/refusal_log.hpp>

#include <cstdio>

namespace uvms::runtime {

std::string WriterId::str() const {
  char buf[64];
  int n = 0;
  for (std::size_t i = 0; i < 12; ++i)
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), i < 11 ? "%02x." : "%02x", bytes[i]);
  std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "|%x.%x.%x.%x", bytes[12], bytes[13], bytes[14],
                bytes[15]);
  return buf;
}

RefusalLog::RefusalLog(Options options) : options_(options), bursts_(options.writers) {}

void RefusalLog::start(Burst& b, const WriterId& w, const char* topic, std::uint32_t vehicle, std::int64_t now) {
  b = Burst{};
  b.open = true;
  b.writer = w;
  b.topic = topic;
  b.vehicle = vehicle;
  b.first_ns = now;
  b.last_ns = now;
}

bool RefusalLog::refused(const WriterId& w, const char* topic, std::uint32_t vehicle, Reject reason,
                         std::int64_t now, Line& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto r = static_cast<std::size_t>(reason);
  Burst* free = nullptr;
  for (Burst& b : bursts_) {
    if (b.open && b.writer == w) {
      ++b.n[r];
      b.last_ns = now;
      return false;
    }
    if (!b.open && free == nullptr) free = &b;
  }
  if (now - window_start_ >= options_.opening_window_ns) {
    window_start_ = now;
    window_openings_ = 0;
  }
  const bool room = free != nullptr && window_openings_ < options_.openings;
  Burst& b = room ? *free : other_;
  const bool opens = !b.open;
  if (opens) {
    start(b, w, topic, vehicle, now);
    ++opened_;
    if (room) ++window_openings_;
  }
  ++b.n[r];
  b.last_ns = now;
  if (!opens) return false;
  char quiet[32];
  std::snprintf(quiet, sizeof quiet, "%.1f", static_cast<double>(options_.quiet_ns) * 1e-9);
  const std::string who = "writer " + w.str() + " for vehicle " + std::to_string(vehicle);
  line.warning = !timingOnly(reason);
  if (room)
    line.text = "refused a " + std::string(topic) + " sample (" + rejectName(reason) + ") from " + who +
           "; its further refusals are counted and summed up after " + quiet + " s without one";
  else
    line.text = "refused a " + std::string(topic) + " sample (" + rejectName(reason) + ") from " + who +
           ": more writers refused than are logged one by one (" + std::to_string(options_.writers) + " at once, " +
           std::to_string(options_.openings) + " per " +
           std::to_string(options_.opening_window_ns / 1000000000) + " s); counting them together as other writers";
  return true;
}

RefusalLog::Line RefusalLog::summary(const Burst& b, bool other) const {
  std::uint64_t total = 0;
  std::string reasons;
  bool warning = false;
  for (std::size_t i = 0; i < b.n.size(); ++i) {
    if (b.n[i] == 0) continue;
    total += b.n[i];
    warning = warning || !timingOnly(static_cast<Reject>(i));
    reasons += (reasons.empty() ? "" : ", ") + std::string(rejectName(static_cast<Reject>(i))) + " " +
               std::to_string(b.n[i]);
  }
  char span[32];
  std::snprintf(span, sizeof span, "%.1f", static_cast<double>(b.last_ns - b.first_ns) * 1e-9);
  const std::string who = (other ? "other writers (the first " : "writer ") + b.writer.str() + " on " +
                          b.topic + (other ? ")" : "");
  return Line{who + ": " + std::to_string(total) + " sample" + (total == 1 ? "" : "s") + " refused over " + span +
                  " s (" + reasons + "); burst over",
              warning};
}

void RefusalLog::expire(std::int64_t now, std::vector<Line>& lines, bool all) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (Burst& b : bursts_) {
    if (!b.open || (!all && now - b.last_ns < options_.quiet_ns)) continue;
    lines.push_back(summary(b, false));
    b.open = false;
  }
  if (other_.open && (all || now - other_.last_ns >= options_.quiet_ns)) {
    lines.push_back(summary(other_, true));
    other_.open = false;
  }
}

std::uint64_t RefusalLog::opened() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return opened_;
}

std::size_t RefusalLog::open() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t n = other_.open ? 1 : 0;
  for (const Burst& b : bursts_) n += b.open ? 1 : 0;
  return n;
}

}  // namespace uvms::runtime
