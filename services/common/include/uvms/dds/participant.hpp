#pragma once
/// @file RAII Fast DDS 2.9 participant and typed endpoints. QoS comes only from the XML
/// profiles (config/qos/); nothing here sets a QoS value in C++.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>

#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <uvms/dds/inbox.hpp>
#include <uvms/dds/topics.hpp>

namespace uvms::dds {

/// Any failure to set up DDS (profile missing, entity refused). One-line message.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ParticipantOptions {
  ParticipantOptions() = default;
  /// The common case (tests, benches): domain, name and QoS file, the rest default.
  ParticipantOptions(std::uint32_t domain, std::string participant_name, std::string qos = "")
      : domain_id(domain), name(std::move(participant_name)), qos_file(std::move(qos)) {}

  std::uint32_t domain_id = 0;
  std::string name = "uvms";  ///< participant name seen by discovery tools
  /// XML profiles file. Empty: FASTRTPS_DEFAULT_PROFILES_FILE if set, else the
  /// repository's config/qos/profiles.xml (compiled-in path) if it exists, else Fast
  /// DDS's built-in participant defaults (and endpoint creation then fails loudly).
  std::string qos_file;
  std::string participant_profile = kParticipantProfile;
  /// Lockstep runs: writers of the lossless streams (profile uvms.lockstep) retry a refused
  /// write until it is accepted or the process is asked to stop, instead of dropping the
  /// sample. A dropped step can never be recomputed, so every consumer would wait for it
  /// forever; a retry only slows the writer down to the slowest reader (back-pressure).
  /// Off for real-time runs, whose loops must not wait.
  bool lossless_retry = false;
  /// Real-time runs: writers of the lockstep-profile streams use profile uvms.realtime
  /// (KEEP_LAST) instead, so a dead or slow reader costs it samples, never a blocked write.
  bool realtime_streams = false;
  /// Set (every service, the recorder): the endpoints of the per-step topics (state,
  /// reference, disturbance applied, compensation, command, supervisor status:
  /// TopicSpec::vehicle_partition) belong to this vehicle. Writers publish in the
  /// partitions {"", "vehicle_<id>"}, readers subscribe in {"vehicle_<id>"} only. So a
  /// service never even matches another vehicle's endpoints, while a tool in the default
  /// partition (uvmsctl, any DDS tool) still sees every vehicle. Unset: default partition.
  /// Why: with one shared partition every writer served the readers of all N vehicles
  /// (acks, repairs, heartbeats and a deserialise-and-drop for 6 N readers per sample), so
  /// the cost per vehicle-step grew with N (docs/performance.md, "Several vehicles").
  std::optional<std::uint32_t> stream_vehicle;
};

/// Set once a stop was requested for this process (SignalWatcher sets it on SIGINT and
/// SIGTERM); ends the lossless writers' retries.
bool process_stop_requested();
void request_process_stop();

/// Which XML file the process loaded ("" = none) and the participant profile used.
struct QosSource {
  std::string file;
  bool participant_profile_found = false;
};

/// Loads the XML profiles once per process (see ParticipantOptions::qos_file). A second
/// call with a different explicit file throws: Fast DDS cannot unload profiles.
QosSource load_qos_profiles(const std::string& qos_file);

/// One DomainParticipant with one Publisher and one Subscriber. Registers every IDL type's
/// TypeObject (registeruvmsTypes) so tools such as Cyclone/Fast DDS monitors can discover
/// the types. Destruction deletes every contained entity, then the participant.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options = ParticipantOptions());
  /// A view of host for one more vehicle of a process that serves several (vehicle_host.hpp):
  /// the same DomainParticipant, default Publisher/Subscriber and topics, plus its own
  /// vehicle-partition pair for `vehicle`. host must have no stream_vehicle of its own and
  /// outlive the view; the view's endpoints must go before it. Throws DdsError.
  Participant(Participant& host, std::uint32_t vehicle);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* native() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  /// The vehicle-partition pair (null unless ParticipantOptions::stream_vehicle is set).
  eprosima::fastdds::dds::Publisher* stream_publisher() const { return stream_publisher_; }
  eprosima::fastdds::dds::Subscriber* stream_subscriber() const { return stream_subscriber_; }
  const QosSource& qos_source() const { return qos_source_; }
  std::uint32_t domain_id() const { return domain_id_; }
  /// The RTPS participant id picked for it (participant_slot.hpp); -1 when Fast DDS chose
  /// (no SHM transport, an id set in the profile, or none free).
  int chosen_participant_id() const { return chosen_id_; }
  bool lossless_retry() const { return lossless_retry_; }
  bool realtime_streams() const { return realtime_streams_; }

  /// The Publisher / Subscriber for spec's endpoints: the vehicle-partition ones for
  /// vehicle_partition topics when stream_vehicle is set, else the default ones.
  eprosima::fastdds::dds::Publisher* publisher_for(const TopicSpec& spec) const;
  eprosima::fastdds::dds::Subscriber* subscriber_for(const TopicSpec& spec) const;

  /// Registers T (once) and returns the topic for spec (created once, shared).
  template <class T>
  eprosima::fastdds::dds::Topic* topic(const TopicSpec& spec) {
    using PubSub = typename TypeTraits<T>::PubSubType;
    return topic_impl(spec, TypeTraits<T>::kName,
                      [] { return eprosima::fastdds::dds::TypeSupport(new PubSub()); });
  }

  /// Transports the participant actually runs, e.g. "SHM+UDPv4" or "UDPv4" ("builtin"
  /// when Fast DDS's built-in set is in use).
  std::string transport_summary() const;

 private:
  eprosima::fastdds::dds::Topic* topic_impl(const TopicSpec& spec, const char* type_name,
                                            eprosima::fastdds::dds::TypeSupport (*make)());

  void createStreamPair();

  Participant* host_ = nullptr;  // set for a vehicle view: owns participant_ and the topics
  std::uint32_t domain_id_ = 0;
  bool lossless_retry_ = false;
  bool realtime_streams_ = false;
  std::optional<std::uint32_t> stream_vehicle_;
  QosSource qos_source_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  int chosen_id_ = -1;  // RTPS participant id this class picked (-1: Fast DDS's own choice)
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::Publisher* stream_publisher_ = nullptr;    // vehicle partitions
  eprosima::fastdds::dds::Subscriber* stream_subscriber_ = nullptr;  // vehicle partition
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

namespace detail {
/// Untyped endpoint creation/deletion (in the .cpp, so the template stays thin).
eprosima::fastdds::dds::DataWriter* create_writer(Participant& participant,
                                                  eprosima::fastdds::dds::Topic* topic,
                                                  const TopicSpec& spec);
eprosima::fastdds::dds::DataReader* create_reader(
    Participant& participant, eprosima::fastdds::dds::Topic* topic, const TopicSpec& spec,
    const char* profile, eprosima::fastdds::dds::DataReaderListener* listener);
void delete_writer(Participant& participant, eprosima::fastdds::dds::DataWriter* writer);
/// Seconds a lossless writer waits at deletion for its readers to acknowledge everything.
inline constexpr int kFlushTimeoutS = 5;
/// Waits (at most kFlushTimeoutS) until every matched reader acknowledged every sample;
/// logs a warning if they did not.
void flush_lossless(eprosima::fastdds::dds::DataWriter* writer, const TopicSpec& spec);
void delete_reader(Participant& participant, eprosima::fastdds::dds::DataReader* reader);
/// Polls the matched count until >= count, the waker stops or timeout. True if matched.
bool wait_matched(const eprosima::fastdds::dds::DataWriter* writer,
                  const eprosima::fastdds::dds::DataReader* reader, int count,
                  std::chrono::milliseconds timeout, const Waker* waker);
/// Logs (once per writer) that a lossless write is being retried.
void warn_write_retry(const TopicSpec& spec);
/// Logs that a reader's own poll found samples no listener call had delivered (the first
/// time, then every 100th): see MissedNotificationPoll.
void note_polled(const char* topic, std::uint64_t times);

/// Service-thread side of a reader: when its FIFO is empty, look into the DDS reader
/// itself at most every 50 ms. Listeners only store, so a missed on_data_available (or one
/// racing with a refill) would otherwise leave a sample in DDS that a lockstep loop waits
/// for for ever; the loops wake at least every 100 ms, so this bounds such a stall.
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
bool is_lossless(const TopicSpec& spec);
}  // namespace detail

/// Typed DataWriter on spec's topic with spec's data_writer profile.
template <class T>
class Writer {
 public:
  Writer(Participant& participant, const TopicSpec& spec)
      : participant_(participant),
        spec_(spec),
        retry_(participant.lossless_retry() && detail::is_lossless(spec)),
        writer_(detail::create_writer(participant, participant.topic<T>(spec), spec)) {}
  /// A lossless writer first waits for its readers to acknowledge every sample: a service
  /// exits as soon as it saw the final state, and deleting the writer drops what a slow
  /// reader (the recorder under load) has not received yet. Not after a stop request.
  ~Writer() {
    if (retry_ && !process_stop_requested()) detail::flush_lossless(writer_, spec_);
    detail::delete_writer(participant_, writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Publishes sample. Fast DDS refuses it when a reliable KEEP_ALL reader is too far
  /// behind for longer than max_blocking_time. A lossless writer (see
  /// ParticipantOptions::lossless_retry) then tries again, each attempt blocking up to
  /// max_blocking_time, until accepted or the process stops (counted in retries()). False
  /// if the sample was not published; counted in failures().
  bool write(const T& sample) {
    // Fast DDS 2.9 takes a non-const void*; it does not modify the sample.
    void* data = const_cast<T*>(&sample);
    bool ok = writer_->write(data);
    while (!ok && retry_ && !process_stop_requested()) {
      if (retries_.fetch_add(1, std::memory_order_relaxed) == 0) detail::warn_write_retry(spec_);
      ok = writer_->write(data);
    }
    (ok ? written_ : failures_).fetch_add(1, std::memory_order_relaxed);
    return ok;
  }
  /// Current number of matched readers.
  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  /// Waits until at least count readers matched (false on timeout or stop).
  bool wait_for_matched(int count, std::chrono::milliseconds timeout,
                        const Waker* waker = nullptr) const {
    return detail::wait_matched(writer_, nullptr, count, timeout, waker);
  }
  std::uint64_t written() const { return written_.load(); }
  std::uint64_t failures() const { return failures_.load(); }
  /// Refused attempts of a lossless writer that were retried (the sample then went out).
  std::uint64_t retries() const { return retries_.load(); }
  eprosima::fastdds::dds::DataWriter* native() const { return writer_; }

 private:
  Participant& participant_;
  TopicSpec spec_;
  bool retry_;
  eprosima::fastdds::dds::DataWriter* writer_;
  std::atomic<std::uint64_t> retries_{0};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> failures_{0};
};

/// FIFO capacity for readers of lockstep streams: far more than the DDS reader history (256
/// per instance, config/qos), so the listener can always take and the DDS history never
/// fills. A full KEEP_ALL reader history refuses every repair the 5 ms heartbeats provoke,
/// and on a starved machine that repair storm stalled whole lockstep runs (Fast DDS 2.9.1,
/// SHM and UDP; docs/qos.md). Only a reader this many steps behind still pushes back.
inline constexpr std::size_t kLockstepFifo = 4096;

struct ReaderOptions {
  /// 0: keep only the latest sample per vehicle. > 0: also queue every sample in a FIFO of
  /// this capacity (lockstep streams); when it is full, samples stay in the DDS reader
  /// (reliable back-pressure on the writer) and are taken as pop() makes room.
  std::size_t fifo_capacity = 0;
  /// Notified after every stored sample (may be null: poll instead).
  Waker* waker = nullptr;
  std::size_t expected_vehicles = 8;  ///< latest-box slots reserved up front
  /// data_reader profile instead of the topic's (e.g. profile::kLockstepWatched); null: the topic's.
  const char* profile = nullptr;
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

/// Typed DataReader on spec's topic with spec's data_reader profile. Its listener only
/// takes samples into the latest box / FIFO and notifies the waker.
template <class T>
class Reader {
 public:
  Reader(Participant& participant, const TopicSpec& spec,
         const ReaderOptions& options = ReaderOptions())
      : participant_(participant),
        topic_(spec.name),
        options_(options),
        latest_(options.expected_vehicles),
        fifo_(options.fifo_capacity),
        listener_(*this) {
    auto* reader = detail::create_reader(participant, participant.topic<T>(spec), spec,
                                         options.profile, &listener_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      reader_ = reader;
      pending_ = true;  // samples may have arrived before reader_ was set
    }
    refill();
  }
  ~Reader() { detail::delete_reader(participant_, reader_); }  // stops callbacks first
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Copies the latest sample of vehicle_id into out; false if none yet.
  bool latest(std::uint32_t vehicle_id, T& out) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_.get(vehicle_id, out);
  }
  /// Number of samples stored in the latest box so far (any vehicle).
  std::uint64_t latest_updates() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_.updates();
  }
  /// Pops the oldest queued sample (FIFO mode); false if empty. Refills from DDS.
  bool pop(T& out) {
    bool got = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      got = fifo_.pop(out);
    }
    if (got) {
      refill();
      return true;
    }
    if (!pollIfDue()) return false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      got = fifo_.pop(out);
    }
    if (got) refill();
    return got;
  }
  /// FIFO mode, FIFO empty: takes what the DDS reader holds that no listener call stored
  /// (at most every 50 ms, MissedNotificationPoll). pop() does this itself; a loop that
  /// waits on queued() without popping calls it.
  void pollMissed() {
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
    return counters_;
  }
  int matched() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }
  bool wait_for_matched(int count, std::chrono::milliseconds timeout,
                        const Waker* waker = nullptr) const {
    return detail::wait_matched(nullptr, reader_, count, timeout, waker);
  }
  eprosima::fastdds::dds::DataReader* native() const { return reader_; }

 private:
  class Listener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    explicit Listener(Reader& owner) : owner_(owner) {}
    // Fast DDS calls this with the DDS reader's own lock held: lock order is always
    // DDS lock -> mutex_, so nothing here may wait for a thread that holds mutex_ and then
    // calls into DDS (refill() never holds mutex_ across a take).
    void on_data_available(eprosima::fastdds::dds::DataReader*) override {
      bool stored = false;
      {
        std::lock_guard<std::mutex> lock(owner_.mutex_);
        if (owner_.refilling_) {
          owner_.pending_ = true;  // the refilling thread takes it, keeping the order
        } else {
          stored = owner_.take_available_locked();
        }
      }
      if (stored && owner_.options_.waker != nullptr) owner_.options_.waker->notify();
    }
    void on_requested_deadline_missed(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override {
      std::lock_guard<std::mutex> lock(owner_.mutex_);
      owner_.counters_.deadline_missed = static_cast<std::uint64_t>(status.total_count);
    }
    void on_liveliness_changed(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
      {
        std::lock_guard<std::mutex> lock(owner_.mutex_);
        owner_.counters_.writers_alive = status.alive_count;
        if (status.not_alive_count_change > 0)
          owner_.counters_.liveliness_lost +=
              static_cast<std::uint64_t>(status.not_alive_count_change);
      }
      if (owner_.options_.waker != nullptr) owner_.options_.waker->notify();
    }
    void on_sample_lost(eprosima::fastdds::dds::DataReader*,
                        const eprosima::fastdds::dds::SampleLostStatus& status) override {
      std::lock_guard<std::mutex> lock(owner_.mutex_);
      owner_.counters_.samples_lost = static_cast<std::uint64_t>(status.total_count);
    }
    void on_requested_incompatible_qos(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override {
      std::lock_guard<std::mutex> lock(owner_.mutex_);
      owner_.counters_.incompatible_qos = static_cast<std::uint64_t>(status.total_count);
    }

   private:
    Reader& owner_;
  };

  /// Stores one taken sample. Caller holds mutex_.
  void store_locked(const T& sample) {
    latest_.store(sample.vehicle_id(), sample);
    if (options_.fifo_capacity > 0) fifo_.push(sample);
    ++counters_.received;
  }
  bool room_locked() const { return options_.fifo_capacity == 0 || !fifo_.full(); }

  /// Listener path (DDS lock held by Fast DDS, mutex_ held by us): takes what fits,
  /// everything in latest-only mode. Leaves the rest in DDS (pending_) when the FIFO is
  /// full: reliable KEEP_ALL back-pressure then reaches the writer.
  bool take_available_locked() {
    if (reader_ == nullptr) {  // callback before construction finished
      pending_ = true;
      return false;
    }
    bool stored = false;
    while (room_locked()) {
      eprosima::fastdds::dds::SampleInfo info;
      if (reader_->take_next_sample(&scratch_, &info) !=
          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        return stored;
      if (!info.valid_data) continue;  // dispose/unregister notifications
      store_locked(scratch_);
      stored = true;
    }
    pending_ = true;  // full: more may be waiting in DDS
    return stored;
  }

  /// Service-thread path: moves samples left in DDS into the FIFO after pop() made room
  /// (or after construction). Takes WITHOUT holding mutex_ (see the lock order above);
  /// while refilling_ the listener defers to us, so samples keep their order.
  void refill() {
    bool stored = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!pending_ || refilling_ || reader_ == nullptr || !room_locked()) return;
      refilling_ = true;
      pending_ = false;
    }
    for (;;) {
      eprosima::fastdds::dds::SampleInfo info;
      const bool got = reader_->take_next_sample(&refill_scratch_, &info) ==
                       eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
      std::lock_guard<std::mutex> lock(mutex_);
      if (got) {
        if (info.valid_data) {
          store_locked(refill_scratch_);
          stored = true;
        }
        if (room_locked()) continue;
        pending_ = true;  // full again: stop, the next pop() resumes
      } else if (pending_) {
        pending_ = false;  // data arrived while we refilled: go round once more
        continue;
      }
      refilling_ = false;
      break;
    }
    if (stored && options_.waker != nullptr) options_.waker->notify();
  }

  // The poll of pop()/pollMissed(); false when not due (nothing looked at).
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
    if (polled > 0) detail::note_polled(topic_, polled);
    return true;
  }

  Participant& participant_;
  const char* topic_;
  ReaderOptions options_;
  detail::MissedNotificationPoll poll_;  // service thread only (pop, pollMissed)
  std::uint64_t polled_ = 0;     // polls that found samples (under mutex_)
  mutable std::mutex mutex_;
  LatestBox<T> latest_;
  BoundedFifo<T> fifo_;
  T scratch_;         // listener's take buffer (used under mutex_)
  T refill_scratch_;  // refill()'s take buffer (only the refilling thread)
  bool pending_ = false;    // samples may be waiting in DDS that we did not take
  bool refilling_ = false;  // a service thread is taking; the listener defers
  ReaderCounters counters_;
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace uvms::dds
