#pragma once
/// @file A vehicle's declared inputs: what one vehicle of a service takes from one topic.
/// The process routes every sample of a topic to the input of its vehicle (process.hpp);
/// the input validates it (the rule set of its type plus the step window of the vehicle's
/// own progress), counts a refusal by reason, and stores what it accepts. A refused sample
/// changes nothing. No DDS here: inputs are unit-tested on their own.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/runtime/waker.hpp>
#include <uvms/runtime/writer_steps.hpp>

namespace uvms::runtime {

/// Why a sample was refused at the reader.
enum class Reject : std::uint8_t {
  kNonFinite,    ///< NaN or infinity in a field
  kOutOfRange,   ///< a value outside its physical range, an enum value that does not exist
  kOutOfWindow,  ///< its step is too far ahead of this vehicle's own progress
  kStale,        ///< its step is already done
  kDuplicate,    ///< a second sample for a step already held
  kNotMonotone,  ///< older than the newest step accepted from its writer (WriterSteps)
  kWrongVehicle, ///< in a vehicle's partition, for a vehicle the process does not serve (Port)
  kCount
};
const char* rejectName(Reject reason);

/// Refusals of one input, by reason.
class Rejections {
 public:
  void add(Reject r, std::uint64_t n = 1) { n_[static_cast<std::size_t>(r)] += n; }
  std::uint64_t count(Reject r) const { return n_[static_cast<std::size_t>(r)]; }
  std::uint64_t total() const;
  /// {"non_finite": n, ...}: only the reasons that occurred.
  nlohmann::json json() const;

 private:
  std::array<std::uint64_t, static_cast<std::size_t>(Reject::kCount)> n_{};
};

/// A rule set for samples of T: the reason to refuse one, or nothing.
template <class T>
using Rules = std::function<std::optional<Reject>(const T&)>;

/// The largest lockstep horizon a supervisor may promise ahead (its --lookahead bound).
inline constexpr std::uint64_t kMaxLookahead = 10000;
/// How far ahead of its reader's progress a plant state may be (a StepInput's ring): 256 ms
/// of jitter at 1 kHz.
inline constexpr std::uint64_t kStateAhead = 256;
/// How far ahead of its reader's progress a sample published ahead (references, forces,
/// statuses) may be: the largest horizon plus the state's window.
inline constexpr std::uint64_t kPromiseAhead = kMaxLookahead + kStateAhead;

/// How far beyond its reader's own progress a sample's step may lie: `ahead` steps past the
/// progress, never past the run's final step. Progress is the step the vehicle reached
/// (setFloor) or, for a follower, the newest step it accepted. In real time the window also
/// moves with the reader's own clock from its first step on, one step per period (+0.1 % for
/// clock drift), and not with the samples it accepts: a stalled or restarted reader still
/// takes the loop's samples, while a forged far-future step (2^64-1, or a finite step far
/// ahead) is refused whatever its values and never moves the window.
class StepWindow {
 public:
  explicit StepWindow(std::uint64_t ahead = std::numeric_limits<std::uint64_t>::max()) : ahead_(ahead) {}
  void setAhead(std::uint64_t ahead) { ahead_ = ahead; }
  void setLastStep(std::uint64_t n) { last_ = n; }
  /// Real time: progress also advances with the clock (step_ns > 0); re-anchors at the next
  /// progress.
  void followClock(std::int64_t step_ns) {
    step_ns_ = step_ns;
    anchored_ = false;
  }
  /// The vehicle reached step k at now_ns.
  void progress(std::uint64_t k, std::int64_t now_ns) {
    if (step_ns_ > 0) {
      if (anchored_) return;  // the clock moves it from here on
      k_ = k;
      t_ = now_ns;
    } else {
      k_ = anchored_ ? std::max(k_, k) : k;
    }
    anchored_ = true;
  }
  bool anchored() const { return anchored_; }
  /// The furthest step admitted at now_ns.
  std::uint64_t top(std::int64_t now_ns) const {
    if (!anchored_) return last_;
    std::uint64_t top = addSat(k_, ahead_);
    if (step_ns_ > 0 && now_ns > t_) {
      const double steps = static_cast<double>(now_ns - t_) / static_cast<double>(step_ns_) * 1.001;
      top = addSat(top, steps >= 1e18 ? std::uint64_t{1} << 60 : static_cast<std::uint64_t>(steps));
    }
    return std::min(top, last_);
  }
  bool admits(std::uint64_t k, std::int64_t now_ns) const { return k <= top(now_ns); }

 private:
  static std::uint64_t addSat(std::uint64_t a, std::uint64_t b) {
    return a > std::numeric_limits<std::uint64_t>::max() - b ? std::numeric_limits<std::uint64_t>::max() : a + b;
  }
  std::uint64_t ahead_;
  std::uint64_t last_ = std::numeric_limits<std::uint64_t>::max();
  std::int64_t step_ns_ = 0;
  bool anchored_ = false;
  std::uint64_t k_ = 0;
  std::int64_t t_ = 0;
};

/// What every input exposes to the join and to the diagnostics.
class InputBase {
 public:
  explicit InputBase(std::string name) : name_(std::move(name)) {}
  virtual ~InputBase() = default;
  InputBase(const InputBase&) = delete;
  InputBase& operator=(const InputBase&) = delete;

  const std::string& name() const { return name_; }
  /// Lockstep: is step k's sample (or promise) here?
  virtual bool has(std::uint64_t k) const = 0;
  /// Real time: is anything usable here at all?
  virtual bool any() const = 0;
  /// Newest step held; -1 when none.
  virtual std::int64_t newest() const = 0;
  /// Arrival [ns] of the sample of step k (0 when unknown or absent).
  virtual std::int64_t arrival(std::uint64_t) const { return 0; }
  /// The vehicle's progress at now_ns: samples below are done, samples far above refused.
  virtual void setFloor(std::uint64_t k, std::int64_t now_ns = 0) { window_.progress(k, now_ns); }
  /// Real time: the newest sample wins. Until the first step sets the floor any step is
  /// taken (a vehicle that joins a running loop, or rejoins after a restart, learns where
  /// the loop is from its samples); later a sample beyond the window moves the window up to
  /// it (a vehicle starved for longer than a window catches up with the loop instead of
  /// refusing it for ever; the steps passed over are abandoned, as real time does anyway).
  /// step_ns: the reader's step period, which moves its window in real time (StepWindow).
  virtual void followNewest(std::int64_t step_ns) { window_.followClock(step_ns); }
  /// Steps above n (the run's final state) are refused as out of window.
  void setLastStep(std::uint64_t n) { window_.setLastStep(n); }
  StepWindow& window() { return window_; }
  const StepWindow& window() const { return window_; }
  enum class Use { kExact, kOlder, kNone };
  /// The join's choice for the step being run (StepInput::used()).
  virtual void use(std::uint64_t, Use) {}

  std::uint64_t received() const { return received_; }
  std::uint64_t accepted() const { return accepted_; }
  const Rejections& rejected() const { return rejected_; }
  /// {"received", "accepted", "rejected": {...}}
  virtual nlohmann::json json() const;

 protected:
  std::uint64_t received_ = 0;
  std::uint64_t accepted_ = 0;
  Rejections rejected_;
  StepWindow window_;

 private:
  std::string name_;
};

/// An input of samples of type T (the process hands them over with offer()).
/// Samples with a step() (every control stream; not requests).
template <class T, class = void>
struct HasStep : std::false_type {};
template <class T>
struct HasStep<T, std::void_t<decltype(std::declval<const T&>().step())>> : std::true_type {};
template <class T>
inline constexpr bool Stepped = HasStep<T>::value;

template <class T>
class InputOf : public InputBase {
 public:
  using InputBase::InputBase;
  /// The type's rule set (null: none beyond what the input itself checks).
  Rules<T> rules;
  /// Validates and stores (the vehicle's lock held). True when accepted; last() is then it.
  bool offer(const T& sample, std::int64_t arrival_ns) { return !admit(sample, arrival_ns, WriterId{}); }
  /// offer() of a sample from writer (unknown: all zero): the reason it was refused, or none.
  std::optional<Reject> admit(const T& sample, std::int64_t arrival_ns, const WriterId& writer) {
    const auto r = check(sample, arrival_ns, writer);
    if (r) rejected_.add(*r);
    return r;
  }
  /// Refuse a sample older than the newest accepted from its writer (WriterSteps): the
  /// per-step streams, whose steps only grow.
  void checkWriterSteps() { writer_steps_on_ = true; }
  /// The sample accepted last (valid while the vehicle's lock is held).
  const T& last() const { return last_; }
  /// The furthest step a sample speaks for (its step; a status also its promises).
  std::function<std::uint64_t(const T&)> furthest_step;

 protected:
  std::uint64_t furthest(const T& s) const {
    if (furthest_step) return furthest_step(s);
    if constexpr (Stepped<T>) return s.step();
    return 0;
  }
  /// Followers: progress is the newest step accepted.
  void followed(const T& s, std::int64_t arrival_ns) {
    if constexpr (Stepped<T>) window_.progress(s.step(), arrival_ns);
  }
  /// Stores an accepted sample; a reason when the input itself refuses it.
  virtual std::optional<Reject> store(const T& sample, std::int64_t arrival_ns) = 0;
  /// False when store() would refuse the sample anyway (stale, duplicate): it keeps that
  /// reason rather than "not monotone" (a start window republished to a late reader).
  virtual bool fresh(const T&) const { return true; }
  T last_{};

 private:
  std::optional<Reject> check(const T& sample, std::int64_t arrival_ns, const WriterId& writer) {
    ++received_;
    if constexpr (Stepped<T>) {
      if (!window_.admits(furthest(sample), arrival_ns)) return Reject::kOutOfWindow;
    }
    if (rules) {
      if (const auto r = rules(sample)) return r;
    }
    if constexpr (Stepped<T>) {
      if (writer_steps_on_ && writer_steps_.backwards(writer, sample.step()) && fresh(sample))
        return Reject::kNotMonotone;
    }
    if (const auto r = store(sample, arrival_ns)) return r;
    if constexpr (Stepped<T>) {
      if (writer_steps_on_) writer_steps_.accepted(writer, sample.step());
    }
    ++accepted_;
    return std::nullopt;
  }
  bool writer_steps_on_ = false;
  WriterSteps writer_steps_;
};

/// Samples by step in a fixed ring over the window [floor, floor + capacity) of the
/// vehicle's progress (allocated once). Also keeps the newest sample for the real-time
/// clock's "older sample" rule.
template <class T>
class StepInput final : public InputOf<T> {
 public:
  explicit StepInput(std::string name, std::size_t capacity = kStateAhead)
      : InputOf<T>(std::move(name)), slots_(capacity == 0 ? 1 : capacity) {}

  bool has(std::uint64_t k) const override { return get(k) != nullptr; }
  bool any() const override { return have_newest_; }
  std::int64_t newest() const override { return have_newest_ ? static_cast<std::int64_t>(newest_.step()) : -1; }
  std::int64_t arrival(std::uint64_t k) const override {
    const Slot& s = slots_[k % slots_.size()];
    return s.full && s.step == k ? s.arrival : 0;
  }
  const T* get(std::uint64_t k) const {
    const Slot& s = slots_[k % slots_.size()];
    return s.full && s.step == k ? &s.sample : nullptr;
  }
  const T* newestSample() const { return have_newest_ ? &newest_ : nullptr; }
  std::int64_t newestArrival() const { return newest_arrival_; }
  void setFloor(std::uint64_t k, std::int64_t now_ns = 0) override {
    this->window_.progress(k, now_ns);
    // Steps below the floor are done: free their slots (a later step of the same slot is
    // refused as out of window until then, so nothing unconsumed is overwritten).
    for (std::uint64_t s = floor_; s < k && s < floor_ + slots_.size(); ++s) {
      Slot& slot = slots_[s % slots_.size()];
      if (slot.step == s) slot.full = false;
    }
    if (!anchored_) {  // the first step: what was taken before it may lie anywhere
      for (Slot& slot : slots_)
        if (slot.full && (slot.step < k || slot.step - k >= slots_.size())) slot.full = false;
      // Nor may a newest taken before it, far beyond the window, serve as a fallback.
      if (have_newest_ && newest_.step() >= k + slots_.size()) have_newest_ = false;
      for (const Slot& slot : slots_)
        if (slot.full && (!have_newest_ || slot.step > newest_.step())) setNewest(slot.sample, slot.arrival);
    }
    anchored_ = true;
    floor_ = std::max(floor_, k);
  }
  void followNewest(std::int64_t step_ns) override {
    this->window_.followClock(step_ns);
    this->window_.setAhead(slots_.size());
    anchored_ = false;
    follow_newest_ = true;
  }
  std::uint64_t floor() const { return floor_; }
  /// Real time: how often the window moved up to a sample beyond it.
  std::uint64_t windowMoves() const { return window_moves_; }
  nlohmann::json json() const override {
    nlohmann::json j = InputBase::json();
    if (follow_newest_) j["window_moves"] = window_moves_;
    return j;
  }
  std::size_t capacity() const { return slots_.size(); }
  void use(std::uint64_t k, InputBase::Use u) override {
    used_ = u == InputBase::Use::kExact ? get(k) : u == InputBase::Use::kOlder ? newestSample() : nullptr;
  }
  /// The sample the clock's policy chose for the step being run; null: none.
  const T* used() const { return used_; }

 protected:
  bool fresh(const T& sample) const override {
    const std::uint64_t k = sample.step();
    if (anchored_ && k < floor_) return false;
    const Slot& slot = slots_[k % slots_.size()];
    return !(slot.full && slot.step >= k);
  }
  std::optional<Reject> store(const T& sample, std::int64_t arrival_ns) override {
    const std::uint64_t k = sample.step();
    if (anchored_) {
      if (k < floor_) {
        // Done already; still the best fallback when newer than anything held.
        if (!have_newest_ || k > newest_.step()) setNewest(sample, arrival_ns);
        return Reject::kStale;
      }
      if (k - floor_ >= slots_.size()) {
        // Real time: the window (admitted by the reader's clock, StepWindow) moves up.
        if (!follow_newest_) return Reject::kOutOfWindow;
        setFloor(k - slots_.size() + 1, arrival_ns);
        ++window_moves_;
      }
    }
    // Before the first step (real time) any step is taken: the newest of each slot.
    Slot& slot = slots_[k % slots_.size()];
    if (slot.full && slot.step == k) return Reject::kDuplicate;
    if (slot.full && slot.step > k) return Reject::kStale;
    slot.step = k;
    slot.full = true;
    slot.arrival = arrival_ns;
    slot.sample = sample;
    this->last_ = sample;
    if (!have_newest_ || k >= newest_.step()) setNewest(sample, arrival_ns);
    return std::nullopt;
  }

 private:
  struct Slot {
    std::uint64_t step = 0;
    bool full = false;
    std::int64_t arrival = 0;
    T sample{};
  };
  void setNewest(const T& sample, std::int64_t arrival_ns) {
    newest_ = sample;
    newest_arrival_ = arrival_ns;
    have_newest_ = true;
  }
  std::vector<Slot> slots_;
  std::uint64_t floor_ = 0;
  bool anchored_ = true;
  bool follow_newest_ = false;
  std::uint64_t window_moves_ = 0;
  T newest_{};
  std::int64_t newest_arrival_ = 0;
  bool have_newest_ = false;
  const T* used_ = nullptr;
};

/// Every accepted sample is absorbed into a Fold object that says which steps it covers
/// (the supervisor's status: the ramps promised through some step). Fold provides
/// std::optional<Reject> absorb(const T&) (a reason: refused, nothing changed), bool has(k),
/// bool any(), std::int64_t newest().
template <class T, class Fold>
class FoldInput final : public InputOf<T> {
 public:
  template <class... Args>
  explicit FoldInput(std::string name, Args&&... args)
      : InputOf<T>(std::move(name)), fold(std::forward<Args>(args)...) {
    this->window_.setAhead(kPromiseAhead);
  }
  bool has(std::uint64_t k) const override { return fold.has(k); }
  bool any() const override { return fold.any(); }
  std::int64_t newest() const override { return fold.newest(); }
  Fold fold;

 protected:
  std::optional<Reject> store(const T& sample, std::int64_t) override {
    if (const auto r = fold.absorb(sample)) return r;
    this->last_ = sample;
    return std::nullopt;
  }
};

/// Samples in arrival order, with their arrival time, for the vehicle to take (events such
/// as requests; a stream the vehicle sorts itself at its own time, as the real-time plant's
/// commands at its tick). At most capacity wait; more are refused as out of window. Its
/// step window (unbounded unless set) follows the newest step accepted.
template <class T>
class EventInput final : public InputOf<T> {
 public:
  explicit EventInput(std::string name, std::size_t capacity = 64) : InputOf<T>(std::move(name)), queue_(capacity) {}
  bool has(std::uint64_t) const override { return !queue_.empty(); }
  bool any() const override { return !queue_.empty(); }
  std::int64_t newest() const override { return -1; }
  bool pop(T& out) {
    std::int64_t arrival = 0;
    return pop(out, arrival);
  }
  bool pop(T& out, std::int64_t& arrival_ns) {
    if (!queue_.pop(item_)) return false;
    out = item_.first;
    arrival_ns = item_.second;
    return true;
  }
  std::size_t size() const { return queue_.size(); }

 protected:
  std::optional<Reject> store(const T& sample, std::int64_t arrival_ns) override {
    item_.first = sample;
    item_.second = arrival_ns;
    if (!queue_.push(item_)) return Reject::kOutOfWindow;
    this->last_ = sample;
    this->followed(sample, arrival_ns);
    return std::nullopt;
  }

 private:
  BoundedFifo<std::pair<T, std::int64_t>> queue_;  // storage allocated once
  std::pair<T, std::int64_t> item_{};
};

/// The newest sample of a stream by step (followers: the reference service following the
/// plant's states). Older or equal steps are counted as stale, not stored.
template <class T>
class LatestInput final : public InputOf<T> {
 public:
  explicit LatestInput(std::string name, std::uint64_t ahead = kStateAhead) : InputOf<T>(std::move(name)) {
    this->window_.setAhead(ahead);
  }
  bool has(std::uint64_t k) const override { return have_ && sample_.step() >= k; }
  bool any() const override { return have_; }
  std::int64_t newest() const override { return have_ ? static_cast<std::int64_t>(sample_.step()) : -1; }
  const T* sample() const { return have_ ? &sample_ : nullptr; }
  std::int64_t newestArrival() const { return arrival_; }

 protected:
  std::optional<Reject> store(const T& sample, std::int64_t arrival_ns) override {
    if (have_ && sample.step() <= sample_.step()) return Reject::kStale;
    sample_ = sample;
    this->last_ = sample;
    arrival_ = arrival_ns;
    have_ = true;
    this->followed(sample, arrival_ns);
    return std::nullopt;
  }

 private:
  T sample_{};
  std::int64_t arrival_ = 0;
  bool have_ = false;
};

}  // namespace uvms::runtime
