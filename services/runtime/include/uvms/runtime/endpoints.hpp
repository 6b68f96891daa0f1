#pragma once
/// @file Typed endpoints on the process's participant: one Writer and one Reader class for
/// every program. A Reader either hands each sample to a sink in the DDS thread that
/// received it (the services: the sink joins it into a vehicle's inputs, process.hpp) or
/// queues it with its arrival time for a thread that waits on a Waker (tools, tests).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <utility>

#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <uvms/runtime/participant.hpp>
#include <uvms/runtime/signals.hpp>
#include <uvms/runtime/time.hpp>
#include <uvms/runtime/waker.hpp>
#include <uvms/runtime/writer_steps.hpp>

namespace uvms::runtime {

namespace detail {
eprosima::fastdds::dds::DataWriter* createWriter(Participant& participant, eprosima::fastdds::dds::Topic* topic,
                                                 const TopicSpec& spec);
eprosima::fastdds::dds::DataReader* createReader(Participant& participant, eprosima::fastdds::dds::Topic* topic,
                                                 const TopicSpec& spec, const char* profile,
                                                 eprosima::fastdds::dds::DataReaderListener* listener);
void deleteWriter(Participant& participant, eprosima::fastdds::dds::DataWriter* writer);
void deleteReader(Participant& participant, eprosima::fastdds::dds::DataReader* reader);
/// Seconds a lossless writer waits at deletion at least for its readers to acknowledge
/// everything; longer when the loop ran slowly (flushLossless).
inline constexpr int kFlushTimeoutS = 5;
/// The finished loop's wall seconds per step (Process, once the loop ends): a slow loop
/// lets its slowest reader trail by a window of slow steps.
void noteLoopPace(double seconds_per_step);
/// How long flushLossless waits for a writer whose flow-control window is window_steps.
double flushAllowanceS(double window_steps);
void flushLossless(eprosima::fastdds::dds::DataWriter* writer, const TopicSpec& spec);
bool waitMatched(const eprosima::fastdds::dds::DataWriter* writer, const eprosima::fastdds::dds::DataReader* reader,
                 int count, std::chrono::milliseconds timeout, const Waker* waker);
void warnWriteRetry(const TopicSpec& spec);
void notePolled(const char* topic, std::uint64_t times);
bool isLossless(const TopicSpec& spec);
/// The GUID of the DataWriter that wrote a sample.
inline WriterId writerOf(const eprosima::fastdds::dds::SampleInfo& info) {
  const auto& guid = info.sample_identity.writer_guid();
  WriterId w;
  for (std::size_t i = 0; i < 12; ++i) w.bytes[i] = guid.guidPrefix.value[i];
  for (std::size_t i = 0; i < 4; ++i) w.bytes[12 + i] = guid.entityId.value[i];
  return w;
}
/// Looks into a queue-mode reader's DDS history at most every 50 ms when its FIFO is empty:
/// a missed on_data_available would otherwise leave a sample in DDS that a waiting tool
/// never sees.
class MissedNotificationPoll {
 public:
  bool due() {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(50)) return false;
    last_ = now;
    return true;
  }

 private:
  std::chrono::steady_clock::time_point last_{};
};
}  // namespace detail

/// Typed DataWriter on spec's topic with spec's data_writer profile (uvms.realtime for the
/// lockstep streams in real-time runs).
template <class T>
class Writer {
 public:
  Writer(Participant& participant, const TopicSpec& spec)
      : participant_(participant),
        spec_(spec),
        retry_(participant.losslessRetry() && detail::isLossless(spec)),
        writer_(detail::createWriter(participant, participant.topic<T>(spec), spec)) {}
  /// A lossless writer first waits (flushAllowanceS at most) for its readers to acknowledge
  /// every sample: deleting it drops what a slow reader has not received yet. Not after a
  /// stop request, and a stop request ends the wait.
  ~Writer() {
    if (retry_ && !stopRequested()) detail::flushLossless(writer_, spec_);
    detail::deleteWriter(participant_, writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Publishes sample. Fast DDS refuses it when a reliable KEEP_ALL reader is too far
  /// behind for longer than max_blocking_time. A lossless writer then tries again until
  /// accepted or the process stops (counted in retries()). False if it was not published.
  bool write(const T& sample) {
    bool ok = attempt(sample);
    while (!ok && retry_ && !stopRequested()) {
      if (retries_.fetch_add(1, std::memory_order_relaxed) == 0) detail::warnWriteRetry(spec_);
      ok = attempt(sample);
    }
    (ok ? written_ : failures_).fetch_add(1, std::memory_order_relaxed);
    return ok;
  }
  /// One attempt, never a retry: for a caller that must not wait (a vehicle's lock held,
  /// a DDS thread). False when refused; the caller keeps the sample (Output, vehicle.hpp).
  bool tryWrite(const T& sample) {
    const bool ok = attempt(sample);
    if (ok) written_.fetch_add(1, std::memory_order_relaxed);
    else refused_.fetch_add(1, std::memory_order_relaxed);
    return ok;
  }
  /// Waits at most timeout for every matched reader to acknowledge every sample (true when
  /// they did; at once for a best-effort writer).
  bool awaitAcknowledged(std::chrono::milliseconds timeout) const {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
               static_cast<std::int32_t>(ns / 1000000000), static_cast<std::uint32_t>(ns % 1000000000))) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  bool waitForMatched(int count, std::chrono::milliseconds timeout, const Waker* waker = nullptr) const {
    return detail::waitMatched(writer_, nullptr, count, timeout, waker);
  }
  std::uint64_t written() const { return written_.load(); }
  std::uint64_t failures() const { return failures_.load(); }
  /// Refused attempts of a lossless writer that were retried (the sample then went out).
  std::uint64_t retries() const { return retries_.load(); }
  /// tryWrite() attempts refused (each kept and written again by its caller, or dropped).
  std::uint64_t refused() const { return refused_.load(); }
  bool lossless() const { return retry_; }
  const TopicSpec& spec() const { return spec_; }
  eprosima::fastdds::dds::DataWriter* native() const { return writer_; }

 private:
  Participant& participant_;
  TopicSpec spec_;
  bool retry_;
  eprosima::fastdds::dds::DataWriter* writer_;
  std::atomic<std::uint64_t> retries_{0};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> failures_{0};
  std::atomic<std::uint64_t> refused_{0};

  bool attempt(const T& sample) {
    // Fast DDS 2.9 takes a non-const void*; it does not modify the sample.
    return writer_->write(const_cast<T*>(&sample));
  }
};

/// FIFO capacity of queue-mode readers of lockstep streams: far more than the DDS reader
/// history (256 per instance), so the listener can always take and the DDS history never
/// fills (a full KEEP_ALL reader history refuses the repairs the heartbeats provoke).
inline constexpr std::size_t kLockstepFifo = 4096;

struct ReaderOptions {
  /// Queue mode: 0 keeps only the latest sample per vehicle; > 0 also queues every sample in
  /// a FIFO of this capacity. When it is full, samples stay in the DDS reader (reliable
  /// back-pressure on the writer) and are taken as pop() makes room.
  std::size_t fifo_capacity = 0;
  Waker* waker = nullptr;             ///< notified after every stored sample (may be null)
  std::size_t expected_vehicles = 8;  ///< latest-box slots reserved up front
  const char* profile = nullptr;      ///< data_reader profile instead of the topic's
};

/// Counters a reader keeps (all monotonic).
struct ReaderCounters {
  std::uint64_t received = 0;          ///< valid samples taken
  std::uint64_t deadline_missed = 0;   ///< requested-deadline-missed (total)
  std::int32_t writers_alive = 0;      ///< liveliness: writers currently alive
  std::uint64_t liveliness_lost = 0;   ///< times a writer became not alive
  std::uint64_t samples_lost = 0;      ///< DDS sample-lost (best-effort gaps)
  std::uint64_t incompatible_qos = 0;  ///< writers refused for incompatible QoS
};

/// Typed DataReader on spec's topic with spec's data_reader profile.
template <class T>
class Reader {
 public:
  /// Called in the DDS thread for every valid sample with its arrival time [ns, monotonic]
  /// and its writer.
  using Sink = std::function<void(const T&, std::int64_t, const WriterId&)>;

  /// Queue mode: the listener takes samples into the latest box / FIFO and notifies the waker.
  Reader(Participant& participant, const TopicSpec& spec, const ReaderOptions& options = ReaderOptions())
      : participant_(participant),
        topic_(spec.name),
        options_(options),
        latest_(options.expected_vehicles),
        fifo_(options.fifo_capacity),
        listener_(*this) {
    open(spec, options.profile);
    refill();
  }
  /// Sink mode: the listener hands every sample to sink, in the DDS thread (never null).
  Reader(Participant& participant, const TopicSpec& spec, Sink sink, const char* profile = nullptr)
      : participant_(participant), topic_(spec.name), sink_(std::move(sink)), fifo_(0), listener_(*this) {
    open(spec, profile);
    pollMissed();
  }
  ~Reader() { detail::deleteReader(participant_, reader_); }  // stops callbacks first
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Copies the latest sample of vehicle_id into out; false if none yet (queue mode).
  bool latest(std::uint32_t vehicle_id, T& out) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_.get(vehicle_id, out);
  }
  std::uint64_t latestUpdates() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_.updates();
  }
  /// Pops the oldest queued sample (queue mode with a FIFO); false if empty. Refills from DDS.
  bool pop(T& out) {
    std::int64_t arrival = 0;
    return pop(out, arrival);
  }
  bool pop(T& out, std::int64_t& arrival_ns) {
    if (popLocked(out, arrival_ns)) {
      refill();
      return true;
    }
    if (!pollIfDue()) return false;
    if (!popLocked(out, arrival_ns)) return false;
    refill();
    return true;
  }
  /// Queue mode: FIFO empty, takes what DDS holds that no listener call stored (at most
  /// every 50 ms). Sink mode: takes and sinks what DDS holds unread (a missed notification).
  void pollMissed() {
    if (sink_) {
      if (reader_ != nullptr && reader_->get_unread_count() > 0) {
        const std::uint64_t n = takeIntoSink(poll_scratch_);
        if (n > 0 && sink_ready_.load()) detail::notePolled(topic_, ++polled_);
      }
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!fifo_.empty()) return;
    }
    (void)pollIfDue();
  }
  std::size_t queued() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return fifo_.size();
  }
  ReaderCounters counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    ReaderCounters c = counters_;
    c.received += sunk_.load(std::memory_order_relaxed);
    return c;
  }
  int matched() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }
  bool waitForMatched(int count, std::chrono::milliseconds timeout, const Waker* waker = nullptr) const {
    return detail::waitMatched(nullptr, reader_, count, timeout, waker);
  }
  eprosima::fastdds::dds::DataReader* native() const { return reader_; }

 private:
  struct Item {
    T sample;
    std::int64_t arrival_ns = 0;
  };
  class Listener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    explicit Listener(Reader& owner) : owner_(owner) {}
    // Fast DDS calls this with the DDS reader's own lock held: the lock order is always DDS
    // lock -> mutex_ (queue mode) or DDS lock -> the sink's locks (sink mode).
    void on_data_available(eprosima::fastdds::dds::DataReader*) override {
      if (owner_.sink_) {
        if (!owner_.sink_ready_.load()) return;  // the constructor takes these itself
        owner_.takeIntoSink(owner_.scratch_);
        return;
      }
      bool stored = false;
      {
        std::lock_guard<std::mutex> lock(owner_.mutex_);
        if (owner_.refilling_)
          owner_.pending_ = true;  // the refilling thread takes it, keeping the order
        else
          stored = owner_.takeAvailableLocked();
      }
      if (stored && owner_.options_.waker != nullptr) owner_.options_.waker->notify();
    }
    void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                      const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) override {
      std::lock_guard<std::mutex> lock(owner_.mutex_);
      owner_.counters_.deadline_missed = static_cast<std::uint64_t>(s.total_count);
    }
    void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::LivelinessChangedStatus& s) override {
      {
        std::lock_guard<std::mutex> lock(owner_.mutex_);
        owner_.counters_.writers_alive = s.alive_count;
        if (s.not_alive_count_change > 0)
          owner_.counters_.liveliness_lost += static_cast<std::uint64_t>(s.not_alive_count_change);
      }
      if (owner_.options_.waker != nullptr) owner_.options_.waker->notify();
    }
    void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& s) override {
      std::lock_guard<std::mutex> lock(owner_.mutex_);
      owner_.counters_.samples_lost = static_cast<std::uint64_t>(s.total_count);
    }
    void on_requested_incompatible_qos(eprosima::fastdds::dds::DataReader*,
                                       const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& s) override {
      std::lock_guard<std::mutex> lock(owner_.mutex_);
      owner_.counters_.incompatible_qos = static_cast<std::uint64_t>(s.total_count);
    }

   private:
    Reader& owner_;
  };

  void open(const TopicSpec& spec, const char* profile) {
    auto* reader = detail::createReader(participant_, participant_.topic<T>(spec), spec, profile, &listener_);
    std::lock_guard<std::mutex> lock(mutex_);
    reader_ = reader;
    pending_ = true;  // samples may have arrived before reader_ was set
    sink_ready_.store(true);
  }

  // Sink mode: every valid sample DDS holds, in order, to the sink. Returns how many.
  std::uint64_t takeIntoSink(T& scratch) {
    std::uint64_t n = 0;
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&scratch, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;  // dispose/unregister notifications
      sunk_.fetch_add(1, std::memory_order_relaxed);
      ++n;
      sink_(scratch, monoNs(), detail::writerOf(info));
    }
    return n;
  }

  bool popLocked(T& out, std::int64_t& arrival_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    const Item* front = fifo_.front();
    if (front == nullptr) return false;
    out = front->sample;
    arrival_ns = front->arrival_ns;
    fifo_.pop(popped_);
    return true;
  }
  void storeLocked(const T& sample) {
    latest_.store(sample.vehicle_id(), sample);
    if (options_.fifo_capacity > 0) {
      stored_.sample = sample;
      stored_.arrival_ns = monoNs();
      fifo_.push(stored_);
    }
    ++counters_.received;
  }
  bool roomLocked() const { return options_.fifo_capacity == 0 || !fifo_.full(); }

  // Listener path (DDS lock held by Fast DDS, mutex_ by us): takes what fits, everything in
  // latest-only mode; leaves the rest in DDS (pending_) when the FIFO is full.
  bool takeAvailableLocked() {
    if (reader_ == nullptr) {
      pending_ = true;
      return false;
    }
    bool stored = false;
    while (roomLocked()) {
      eprosima::fastdds::dds::SampleInfo info;
      if (reader_->take_next_sample(&scratch_, &info) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        return stored;
      if (!info.valid_data) continue;
      storeLocked(scratch_);
      stored = true;
    }
    pending_ = true;  // full: more may be waiting in DDS
    return stored;
  }

  // Waiting thread's path: moves samples left in DDS into the FIFO after pop() made room.
  // Takes WITHOUT holding mutex_ (the lock order above); while refilling_ the listener defers.
  void refill() {
    if (sink_) return;
    bool stored = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!pending_ || refilling_ || reader_ == nullptr || !roomLocked()) return;
      refilling_ = true;
      pending_ = false;
    }
    for (;;) {
      eprosima::fastdds::dds::SampleInfo info;
      const bool got = reader_->take_next_sample(&poll_scratch_, &info) ==
                       eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
      std::lock_guard<std::mutex> lock(mutex_);
      if (got) {
        if (info.valid_data) {
          storeLocked(poll_scratch_);
          stored = true;
        }
        if (roomLocked()) continue;
        pending_ = true;  // full again: the next pop() resumes
      } else if (pending_) {
        pending_ = false;  // data arrived while we refilled: go round once more
        continue;
      }
      refilling_ = false;
      break;
    }
    if (stored && options_.waker != nullptr) options_.waker->notify();
  }

  bool pollIfDue() {
    if (options_.fifo_capacity == 0 || !poll_.due()) return false;
    std::uint64_t before = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      before = counters_.received;
      pending_ = true;
    }
    refill();
    std::uint64_t polled = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (counters_.received > before) polled = ++polled_;
    }
    if (polled > 0) detail::notePolled(topic_, polled);
    return true;
  }

  Participant& participant_;
  const char* topic_;
  Sink sink_;
  std::atomic<bool> sink_ready_{false};
  std::atomic<std::uint64_t> sunk_{0};
  ReaderOptions options_;
  detail::MissedNotificationPoll poll_;
  std::uint64_t polled_ = 0;
  mutable std::mutex mutex_;
  LatestBox<T> latest_;
  BoundedFifo<Item> fifo_;
  Item stored_;
  Item popped_;
  T scratch_;       // the listener's take buffer
  T poll_scratch_;  // refill()'s and pollMissed()'s take buffer
  bool pending_ = false;
  bool refilling_ = false;
  ReaderCounters counters_;
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace uvms::runtime
