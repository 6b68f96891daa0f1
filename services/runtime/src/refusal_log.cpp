#include <uvms/runtime/refusal_log.hpp>

#include <cstdio>

namespace uvms::runtime {

void WriterId::format(char* out, std::size_t size) const {
  std::snprintf(out, size, "%02x.%02x.%02x.%02x.%02x.%02x.%02x.%02x.%02x.%02x.%02x.%02x|%x.%x.%x.%x", bytes[0],
                bytes[1], bytes[2], bytes[3], bytes[4], bytes[5], bytes[6], bytes[7], bytes[8], bytes[9], bytes[10],
                bytes[11], bytes[12], bytes[13], bytes[14], bytes[15]);
}

std::string WriterId::str() const {
  char buf[64];
  format(buf, sizeof buf);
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
  Line line;
  summaryInto(b, other, line);
  return line;
}

void RefusalLog::summaryInto(const Burst& b, bool other, Line& line) const {
  // Fixed buffers only: the loop thread calls this while the loop runs.
  std::uint64_t total = 0;
  char reasons[128];
  std::size_t used = 0;
  reasons[0] = '\0';
  bool warning = false;
  for (std::size_t i = 0; i < b.n.size(); ++i) {
    if (b.n[i] == 0) continue;
    total += b.n[i];
    warning = warning || !timingOnly(static_cast<Reject>(i));
    if (used < sizeof reasons) {
      const int n = std::snprintf(reasons + used, sizeof reasons - used, "%s%s %llu", used == 0 ? "" : ", ",
                                  rejectName(static_cast<Reject>(i)), static_cast<unsigned long long>(b.n[i]));
      if (n > 0) used += static_cast<std::size_t>(n);
    }
  }
  char guid[64];
  b.writer.format(guid, sizeof guid);
  char text[kLineChars];
  // The counts by reason last: a line longer than kLineChars loses only their tail.
  std::snprintf(text, sizeof text, "%s%s on %s%s: %llu sample%s refused over %.1f s, burst over (%s)",
                other ? "other writers (the first " : "writer ", guid, b.topic, other ? ")" : "",
                static_cast<unsigned long long>(total), total == 1 ? "" : "s",
                static_cast<double>(b.last_ns - b.first_ns) * 1e-9, reasons);
  line.text.assign(text);
  line.warning = warning;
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

std::size_t RefusalLog::expireInto(std::int64_t now, std::vector<Line>& lines, bool all) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t n = 0;
  for (Burst& b : bursts_) {
    if (!b.open || (!all && now - b.last_ns < options_.quiet_ns) || n >= lines.size()) continue;
    summaryInto(b, false, lines[n++]);
    b.open = false;
  }
  if (other_.open && n < lines.size() && (all || now - other_.last_ns >= options_.quiet_ns)) {
    summaryInto(other_, true, lines[n++]);
    other_.open = false;
  }
  return n;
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
