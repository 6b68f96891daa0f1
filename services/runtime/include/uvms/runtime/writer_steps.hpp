#pragma once
/// @file Who wrote a sample (its DataWriter's GUID, without DDS types) and the "monotone
/// steps per writer" rule: the newest step each writer of one input had accepted, in a
/// table of fixed size. No DDS here: the rule is unit-tested on its own.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace uvms::runtime {

/// A DataWriter's GUID: prefix (12 bytes: its participant) and entity id (4). All zero:
/// unknown (a sample offered without one, as in unit tests).
struct WriterId {
  std::array<std::uint8_t, 16> bytes{};
  bool known() const {
    for (const auto b : bytes)
      if (b != 0) return true;
    return false;
  }
  bool operator==(const WriterId& o) const { return bytes == o.bytes; }
  bool operator!=(const WriterId& o) const { return !(*this == o); }
  /// As Fast DDS prints a GUID: "01.0f.3c.…|0.0.1.3" (prefix, two hex digits per byte, then
  /// the entity id), so a log line matches what DDS tools show.
  std::string str() const;
  /// The same into out (at most size chars with the terminating 0): no allocation.
  void format(char* out, std::size_t size) const;
};

/// The newest step accepted from each writer of one input (a vehicle's stream of one
/// topic). A sample older than it is "not monotone": the steps of every per-step stream only
/// grow, and a restarted writer is a new GUID. Step 0 is the exception: with it a writer
/// starts over (the reference and the disturbance injector republish their start window to
/// a reader that matched late). Fixed size: past kWriters writers, the one heard from least
/// recently is forgotten (counted), so a flood of forged writers costs no memory.
class WriterSteps {
 public:
  static constexpr std::size_t kWriters = 8;
  /// Would a sample of step k from w go backwards?
  bool backwards(const WriterId& w, std::uint64_t k) const {
    if (k == 0 || !w.known()) return false;
    for (const Entry& e : entries_)
      if (e.used > 0 && e.id == w) return k < e.step;
    return false;
  }
  /// A sample of step k from w was accepted.
  void accepted(const WriterId& w, std::uint64_t k) {
    if (!w.known()) return;
    Entry* slot = &entries_[0];
    for (Entry& e : entries_) {
      if (e.used > 0 && e.id == w) {
        slot = &e;
        break;
      }
      if (e.used < slot->used) slot = &e;  // empty (0) or least recent
    }
    if (slot->used > 0 && slot->id != w) ++forgotten_;
    slot->id = w;
    slot->step = k;
    slot->used = ++clock_;
  }
  /// Writers held now (at most kWriters).
  std::size_t size() const {
    std::size_t n = 0;
    for (const Entry& e : entries_) n += e.used > 0 ? 1 : 0;
    return n;
  }
  /// Writers dropped from the table to make room for another.
  std::uint64_t forgotten() const { return forgotten_; }

 private:
  struct Entry {
    WriterId id;
    std::uint64_t step = 0;
    std::uint64_t used = 0;  // 0: empty; else when last accepted (a counter)
  };
  std::array<Entry, kWriters> entries_{};
  std::uint64_t clock_ = 0;
  std::uint64_t forgotten_ = 0;
};

}  // namespace uvms::runtime
