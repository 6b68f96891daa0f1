#include <uvms/recording/recorder.hpp>

#include <spdlog/spdlog.h>

namespace uvms::recording {

namespace {

/// One lockstep stream: its reader and at most one sample taken but not yet accepted by
/// the joiner (held so the reader stops taking: reliable back-pressure, nothing dropped).
template <class T>
struct Stream {
  Stream(dds::Participant& p, const dds::TopicSpec& spec, const dds::ReaderOptions& o)
      : reader(p, spec, o) {}
  dds::Reader<T> reader;
  T pending;
  bool has_pending = false;

  /// Samples a feed would take now (a held sample waits for the joiner, not for DDS).
  std::size_t readyCount() const { return has_pending ? 0 : reader.queued(); }
  bool ready() const { return readyCount() > 0; }

  /// Moves samples into the joiner until it refuses one or the reader is empty.
  /// Returns how many were consumed.
  long feed(StepJoiner& joiner, std::uint32_t vehicle) {
    long n = 0;
    for (;;) {
      if (!has_pending) {
        if (!reader.pop(pending)) return n;
        has_pending = true;
      }
      if (pending.vehicle_id() != vehicle) {
        has_pending = false;
        continue;
      }
      joiner.joinLate(pending.step());
      if (!joiner.accepts(pending.step())) return n;
      joiner.add(pending);
      has_pending = false;
      ++n;
    }
  }
};

}  // namespace

struct Recorder::Streams {
  Streams(dds::Participant& p, const dds::ReaderOptions& o)
      : state(p, dds::kPlantStateTopic, o),
        ref(p, dds::kReferenceTopic, o),
        cmd(p, dds::kActuatorCommandTopic, o),
        comp(p, dds::kCompensationTopic, o),
        dist(p, dds::kDisturbanceAppliedTopic, o),
        status(p, dds::kSupervisorStatusTopic, dds::ReaderOptions{0, o.waker, 8}) {}
  Stream<::uvms::PlantState> state;
  Stream<::uvms::Reference> ref;
  Stream<::uvms::ActuatorCommand> cmd;
  Stream<::uvms::Compensation> comp;
  Stream<::uvms::DisturbanceApplied> dist;
  dds::Reader<::uvms::SupervisorStatus> status;
};

Recorder::Recorder(dds::Participant& participant, dds::Waker& waker,
                   const RecorderOptions& options, sim::SampleSink& sink)
    : waker_(waker), options_(options), joiner_(options.join, sink) {
  dds::ReaderOptions ro;
  ro.fifo_capacity = options.fifo_capacity;
  ro.waker = &waker;
  streams_ = std::make_unique<Streams>(participant, ro);
}

Recorder::~Recorder() = default;

RecordResult Recorder::run() {
  using clock = std::chrono::steady_clock;
  RecordResult result;
  const auto t0 = clock::now();
  clock::time_point final_seen_at{};
  clock::time_point first_state_at{};  // the duration counts from here
  const std::uint32_t v = options_.vehicle_id;
  Streams& s = *streams_;
  bool matched_reported = !options_.on_writers_matched;
  for (;;) {
    if (!matched_reported && s.ref.reader.matched() > 0 && s.cmd.reader.matched() > 0 &&
        s.comp.reader.matched() > 0 && s.dist.reader.matched() > 0 && s.status.matched() > 0) {
      matched_reported = true;
      options_.on_writers_matched();
    }
    // Order matters only for back-pressure: the state stream goes last so a row's other
    // parts are in before its state can close it (realtime).
    const long fed = s.ref.feed(joiner_, v) + s.dist.feed(joiner_, v) +
                     s.comp.feed(joiner_, v) + s.cmd.feed(joiner_, v) + s.state.feed(joiner_, v);
    if (joiner_.done()) {
      result.complete = true;
      break;
    }
    if (waker_.stop_requested()) {
      result.stopped = true;
      break;
    }
    const auto now = clock::now();
    if (first_state_at == clock::time_point{} && s.state.reader.counters().received > 0)
      first_state_at = now;
    if (first_state_at == clock::time_point{} && options_.first_state_timeout.count() > 0 &&
        now - t0 >= options_.first_state_timeout) {
      result.no_state = true;
      break;
    }
    if (joiner_.final_state_seen()) {
      // The grace runs from the last sample taken: a loaded machine may deliver the last
      // steps' other streams seconds after the final state, but it keeps delivering.
      if (final_seen_at == clock::time_point{} || fed > 0) final_seen_at = now;
      if (now - final_seen_at > options_.finish_grace) {
        spdlog::warn("final state seen but rows from step {} still incomplete, nothing new "
                     "for {} ms; writing them as they are",
                     joiner_.next_step(), options_.finish_grace.count());
        result.complete = options_.join.clock == Clock::kRealtime;
        break;
      }
    }
    if (options_.duration.count() > 0 && first_state_at != clock::time_point{} &&
        now - first_state_at >= options_.duration) {
      result.complete = true;
      break;
    }
    const auto any_ready = [&] {
      return s.state.ready() || s.ref.ready() || s.cmd.ready() || s.comp.ready() ||
             s.dist.ready();
    };
    if (fed > 0 || any_ready()) {
      // Samples are flowing: collect a batch instead of waking for each one.
      waker_.wait_for(options_.batch_wait, [&] {
        return s.state.readyCount() + s.ref.readyCount() + s.cmd.readyCount() +
                   s.comp.readyCount() + s.dist.readyCount() >=
               options_.batch_samples;
      });
    } else {
      waker_.wait_for(std::chrono::milliseconds(50), any_ready);
    }
  }
  joiner_.finish();
  result.join = joiner_.counters();
  result.received[0] = s.state.reader.counters().received;
  result.received[1] = s.ref.reader.counters().received;
  result.received[2] = s.cmd.reader.counters().received;
  result.received[3] = s.comp.reader.counters().received;
  result.received[4] = s.dist.reader.counters().received;
  result.received[5] = s.status.counters().received;
  ::uvms::SupervisorStatus st;
  if (s.status.latest(v, st)) {
    result.last_mode = st.mode();
    result.switch_count = st.switch_count();
  }
  result.status_updates = s.status.latest_updates();
  result.wall_seconds = std::chrono::duration<double>(clock::now() - t0).count();
  return result;
}

}  // namespace uvms::recording
