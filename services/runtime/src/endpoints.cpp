#include <uvms/runtime/endpoints.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>

#include <spdlog/spdlog.h>

namespace uvms::runtime::detail {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

void warnWriteRetry(const TopicSpec& spec) {
  spdlog::warn("{}: a reader is behind and the writer's history is full; retrying (lockstep streams are lossless)",
               spec.name);
}

void notePolled(const char* topic, std::uint64_t times) {
  if (times == 1 || times % 100 == 0)
    spdlog::info("{}: a poll took sample(s) no listener call had stored yet ({} time(s) so far): a "
                 "notification was late or missed",
                 topic, times);
}

bool isLossless(const TopicSpec& spec) { return std::strcmp(spec.profile, profile::kLockstep) == 0; }

fdds::DataWriter* createWriter(Participant& participant, fdds::Topic* topic, const TopicSpec& spec) {
  const char* profile = participant.realtimeStreams() && isLossless(spec) ? profile::kRealtime : spec.profile;
  fdds::DataWriterQos qos;
  auto* publisher = participant.publisherFor(spec);
  if (publisher->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("no data_writer QoS profile '") + profile + "' (topic " + spec.name +
                   ") in the QoS files " + participant.qosSource().describe() + " (endpoints.xml defines them)");
  fdds::DataWriter* writer = publisher->create_datawriter_with_profile(topic, profile);
  if (writer == nullptr)
    throw DdsError(std::string("cannot create writer on ") + spec.name + " with profile " + profile);
  return writer;
}

fdds::DataReader* createReader(Participant& participant, fdds::Topic* topic, const TopicSpec& spec,
                               const char* profile, fdds::DataReaderListener* listener) {
  const char* name = profile != nullptr ? profile : spec.profile;
  fdds::DataReaderQos qos;
  auto* subscriber = participant.subscriberFor(spec);
  if (subscriber->get_datareader_qos_from_profile(name, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("no data_reader QoS profile '") + name + "' (topic " + spec.name +
                   ") in the QoS files " + participant.qosSource().describe() + " (endpoints.xml defines them)");
  fdds::DataReader* reader =
      subscriber->create_datareader_with_profile(topic, name, listener, fdds::StatusMask::all());
  if (reader == nullptr) throw DdsError(std::string("cannot create reader on ") + spec.name + " with profile " + name);
  return reader;
}

void deleteWriter(Participant&, fdds::DataWriter* writer) {
  if (writer == nullptr) return;
  // Fast DDS 2.9.1's ~StatefulWriter releases the history's samples one by one (each reset
  // to sequence number 0) before it stops the periodic heartbeat; a heartbeat in between,
  // due while samples are unacknowledged (a reader gone), walks the "holes" from 1 towards
  // 0 through 2^64 numbers holding the writer's lock: the process hangs. Emptying the
  // history first, under that lock, leaves the destructor nothing to release.
  writer->clear_history(nullptr);
  const_cast<fdds::Publisher*>(writer->get_publisher())->delete_datawriter(writer);
}

void deleteReader(Participant&, fdds::DataReader* reader) {
  if (reader != nullptr) const_cast<fdds::Subscriber*>(reader->get_subscriber())->delete_datareader(reader);
}

namespace {
std::atomic<double> g_loop_pace_s{0.0};
}

void noteLoopPace(double seconds_per_step) {
  if (std::isfinite(seconds_per_step) && seconds_per_step > 0.0) g_loop_pace_s.store(seconds_per_step);
}

// A reader within the writer's flow-control window (KEEP_ALL: the writer blocks when a
// reader is window_steps behind) trails by at most that many steps when the loop ends; at
// the loop's own pace it catches up in window x pace. Twice that, kFlushTimeoutS at least.
double flushAllowanceS(double window_steps) {
  return std::max(static_cast<double>(kFlushTimeoutS), 2.0 * window_steps * g_loop_pace_s.load());
}

void flushLossless(fdds::DataWriter* writer, const TopicSpec& spec) {
  if (writer == nullptr) return;
  fdds::PublicationMatchedStatus status;
  writer->get_publication_matched_status(status);
  if (status.current_count == 0) return;
  const fdds::DataWriterQos qos = writer->get_qos();
  const double window = qos.history().kind == fdds::KEEP_ALL_HISTORY_QOS
                            ? static_cast<double>(std::max(1, qos.resource_limits().max_samples_per_instance))
                            : static_cast<double>(std::max(1, qos.history().depth));
  const double allowance = flushAllowanceS(window);
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(allowance));
  // In slices, so a stop request (the launcher's SIGTERM) ends the wait at once.
  while (!stopRequested()) {
    if (writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 100000000u)) == ReturnCode_t::RETCODE_OK)
      return;
    if (std::chrono::steady_clock::now() >= deadline) break;
  }
  spdlog::warn("{}: {} reader(s) had not acknowledged every sample {:.1f} s after the end ({}); deleting the "
               "writer anyway (a reader may miss the last steps)",
               spec.name, status.current_count,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
               stopRequested() ? std::string("stop requested") : fmt::format("allowed {:.1f} s", allowance));
}

bool waitMatched(const fdds::DataWriter* writer, const fdds::DataReader* reader, int count,
                 std::chrono::milliseconds timeout, const Waker* waker) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int current = 0;
    if (writer != nullptr) {
      fdds::PublicationMatchedStatus status;
      writer->get_publication_matched_status(status);
      current = status.current_count;
    } else if (reader != nullptr) {
      fdds::SubscriptionMatchedStatus status;
      reader->get_subscription_matched_status(status);
      current = status.current_count;
    }
    if (current >= count) return true;
    if ((waker != nullptr && waker->stopRequested()) || stopRequested() ||
        std::chrono::steady_clock::now() >= deadline)
      return false;
    // Discovery takes milliseconds to seconds; polling at 10 ms costs nothing here.
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace uvms::runtime::detail
