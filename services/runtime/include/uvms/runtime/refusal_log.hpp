#pragma once
/// @file The log of refused samples, per writer and rate-limited: one line at the first
/// refusal of a burst (topic, reason, the writer's GUID) and one summary with the counts by
/// reason once the writer has refused nothing for `quiet_ns`, never a line per sample. The
/// table is fixed: at most `writers` bursts are followed at once and at most `openings` are
/// opened per `opening_window_ns`; refusals beyond either go to one "other writers" burst,
/// so a flood from many forged writers costs neither memory nor log lines. No DDS and no
/// clock reads here (times are given); thread-safe (the readers' threads and the loop's).
#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <uvms/runtime/inputs.hpp>
#include <uvms/runtime/writer_steps.hpp>

namespace uvms::runtime {

class RefusalLog {
 public:
  /// A line to log; a warning when it names a refusal for what the sample holds (invalid,
  /// out of window, not monotone, wrong vehicle), info when only for its timing (stale,
  /// duplicate: late samples of a real-time loop).
  struct Line {
    std::string text;
    bool warning = true;
  };
  static bool timingOnly(Reject r) { return r == Reject::kStale || r == Reject::kDuplicate; }
  struct Options {
    std::int64_t quiet_ns = 1000000000;            ///< a burst ends after this without a refusal
    std::size_t writers = 16;                      ///< bursts followed at once
    std::size_t openings = 8;                      ///< bursts opened per window
    std::int64_t opening_window_ns = 10000000000;  ///< that window
  };
  RefusalLog() : RefusalLog(Options{}) {}
  explicit RefusalLog(Options options);

  /// A sample of `topic` (a static string) for `vehicle` from w was refused for `reason` at
  /// now. True when it opens a burst: `line` is then the line to log.
  bool refused(const WriterId& w, const char* topic, std::uint32_t vehicle, Reject reason, std::int64_t now,
               Line& line);
  /// Ends the bursts quiet since now - quiet_ns (every open one when `all`: the end of the
  /// run) and appends their summary lines.
  void expire(std::int64_t now, std::vector<Line>& lines, bool all = false);
  /// As expire, but into lines[0..n) of a vector the caller sized to maxLines() once, and
  /// returns n: the loop thread's call, which allocates nothing (each text keeps its
  /// capacity; a summary is at most kLineChars).
  std::size_t expireInto(std::int64_t now, std::vector<Line>& lines, bool all = false);
  std::size_t maxLines() const { return options_.writers + 1; }
  static constexpr std::size_t kLineChars = 210;  // with the log prefix within spdlog's 250-char inline buffer

  /// Bursts opened since start (the "other writers" one included), and those open now.
  std::uint64_t opened() const;
  std::size_t open() const;

 private:
  struct Burst {
    bool open = false;
    WriterId writer;
    const char* topic = "";
    std::uint32_t vehicle = 0;
    std::int64_t first_ns = 0;
    std::int64_t last_ns = 0;
    std::array<std::uint64_t, static_cast<std::size_t>(Reject::kCount)> n{};
  };
  Line summary(const Burst& b, bool other) const;
  void summaryInto(const Burst& b, bool other, Line& line) const;
  static void start(Burst& b, const WriterId& w, const char* topic, std::uint32_t vehicle, std::int64_t now);

  Options options_;
  mutable std::mutex mutex_;
  std::vector<Burst> bursts_;  // options_.writers of them, allocated once
  Burst other_;
  std::int64_t window_start_ = 0;
  std::size_t window_openings_ = 0;
  std::uint64_t opened_ = 0;
};

}  // namespace uvms::runtime
