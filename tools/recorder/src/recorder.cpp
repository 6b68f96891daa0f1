#include <uvms/recording/recorder.hpp>

#include <spdlog/spdlog.h>

#include <uvms/runtime/time.hpp>

namespace uvms::recording {

void RecordingEnd::fed(bool state, std::int64_t now_ns) {
  last_fed_ns_ = now_ns;
  if (state && first_state_ns_ == 0) first_state_ns_ = now_ns;
}

RecordingEnd::State RecordingEnd::check(const StepJoiner& joiner, std::int64_t now) {
  using std::chrono::nanoseconds;
  const auto ns = [](std::chrono::milliseconds ms) { return std::chrono::duration_cast<nanoseconds>(ms).count(); };
  if (joiner.done()) return State::kComplete;
  if (first_state_ns_ == 0 && options_.first_state_timeout.count() > 0 &&
      now - start_ns_ >= ns(options_.first_state_timeout))
    return State::kNoState;
  if (joiner.final_state_seen() && now - last_fed_ns_ > ns(options_.finish_grace)) {
    // The grace runs from the last sample fed: a loaded machine may deliver the last steps'
    // other streams seconds after the final state, but it keeps delivering.
    spdlog::warn("final state seen but rows from step {} still incomplete, nothing new for {} ms; writing them "
                 "as they are",
                 joiner.next_step(), options_.finish_grace.count());
    return options_.join.clock == Clock::kRealtime ? State::kComplete : State::kIncomplete;
  }
  if (options_.duration.count() > 0 && first_state_ns_ != 0) {
    if (first_row_ns_ == 0 && joiner.counters().rows > 0) first_row_ns_ = now;
    if (first_row_ns_ != 0) return now - first_row_ns_ >= ns(options_.duration) ? State::kComplete : State::kRunning;
    const auto no_row = options_.first_state_timeout.count() > 0 ? options_.first_state_timeout : options_.duration;
    if (now - first_state_ns_ >= ns(no_row)) return State::kComplete;  // no row: the caller says so
  }
  return State::kRunning;
}

namespace {

/// One stream: its reader and at most one sample taken but not yet accepted by the joiner
/// (held so the reader stops taking: reliable back-pressure, nothing dropped).
template <class T>
struct Stream {
  Stream(runtime::Participant& p, const runtime::TopicSpec& spec, const runtime::ReaderOptions& o) : reader(p, spec, o) {}
  runtime::Reader<T> reader;
  T pending;
  bool has_pending = false;

  std::size_t readyCount() const { return has_pending ? 0 : reader.queued(); }
  bool ready() const { return readyCount() > 0; }
  /// Moves samples into the joiner until it refuses one or the reader is empty.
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
  Streams(runtime::Participant& p, const runtime::ReaderOptions& o)
      : state(p, runtime::kPlantStateTopic, o),
        ref(p, runtime::kReferenceTopic, o),
        cmd(p, runtime::kActuatorCommandTopic, o),
        comp(p, runtime::kCompensationTopic, o),
        dist(p, runtime::kDisturbanceAppliedTopic, o),
        status(p, runtime::kSupervisorStatusTopic, runtime::ReaderOptions{0, o.waker, 8}) {}
  Stream<::uvms::PlantState> state;
  Stream<::uvms::Reference> ref;
  Stream<::uvms::ActuatorCommand> cmd;
  Stream<::uvms::Compensation> comp;
  Stream<::uvms::DisturbanceApplied> dist;
  runtime::Reader<::uvms::SupervisorStatus> status;
};

Recorder::Recorder(runtime::Participant& participant, runtime::Waker& waker, const RecorderOptions& options,
                   sim::SampleSink& sink)
    : waker_(waker), options_(options), joiner_(options.join, sink) {
  runtime::ReaderOptions ro;
  ro.fifo_capacity = 2 * runtime::kLockstepFifo;
  ro.waker = &waker;
  streams_ = std::make_unique<Streams>(participant, ro);
}

Recorder::~Recorder() = default;

RecordResult Recorder::run() {
  RecordResult result;
  RecordingEnd end(options_);
  const std::int64_t t0 = runtime::monoNs();
  end.start(t0);
  const std::uint32_t v = options_.vehicle_id;
  Streams& s = *streams_;
  for (;;) {
    // The state stream goes last, so a row's other parts are in before its state can close
    // it (real time).
    const long others = s.ref.feed(joiner_, v) + s.dist.feed(joiner_, v) + s.comp.feed(joiner_, v) + s.cmd.feed(joiner_, v);
    const long states = s.state.feed(joiner_, v);
    const std::int64_t now = runtime::monoNs();
    if (others + states > 0) end.fed(states > 0, now);
    if (waker_.stopRequested()) {
      result.stopped = true;
      break;
    }
    const RecordingEnd::State state = end.check(joiner_, now);
    if (state != RecordingEnd::State::kRunning) {
      result.complete = state == RecordingEnd::State::kComplete;
      result.no_state = state == RecordingEnd::State::kNoState;
      break;
    }
    waker_.waitFor(std::chrono::milliseconds(50), [&] {
      return s.state.ready() || s.ref.ready() || s.cmd.ready() || s.comp.ready() || s.dist.ready();
    });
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
  result.wall_seconds = static_cast<double>(runtime::monoNs() - t0) * 1e-9;
  return result;
}

}  // namespace uvms::recording
