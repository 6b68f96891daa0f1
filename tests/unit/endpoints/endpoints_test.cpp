// In-process tests of the runtime's DDS side: the waker and inbox containers, IDL <-> Eigen
// conversions, reader/writer pairs in a single participant (FIFO back-pressure, the sink
// mode), participant ids and their claims.
#include <thread>

#include <gtest/gtest.h>

#include <uvms/conversions/conversions.hpp>
#include <uvms/runtime/endpoints.hpp>
#include <uvms/runtime/participant.hpp>
#include <uvms/runtime/participant_slot.hpp>
#include <uvms/runtime/waker.hpp>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <mutex>
#include <vector>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <uvms/testing/domains.hpp>

using namespace uvms::runtime;
using namespace uvms::conversions;

namespace {
ParticipantOptions unitParticipant(std::uint32_t domain, const char* name) {
  ParticipantOptions o;
  o.domain_id = domain;
  o.name = name;
  o.qos = {UVMS_QOS_DIR "/endpoints.xml", UVMS_QOS_DIR "/shm_udp.xml"};
  return o;
}
}  // namespace

TEST(EndpointInbox, LatestBoxKeepsNewestPerKey) {
  LatestBox<int> box(2);
  int v = 0;
  EXPECT_FALSE(box.get(1, v));
  box.store(1, 10);
  box.store(2, 20);
  box.store(1, 11);
  ASSERT_TRUE(box.get(1, v));
  EXPECT_EQ(v, 11);
  ASSERT_TRUE(box.get(2, v));
  EXPECT_EQ(v, 20);
  EXPECT_EQ(box.size(), 2u);
  EXPECT_EQ(box.updates(), 3u);
}

TEST(EndpointInbox, BoundedFifoRefusesWhenFullAndKeepsOrder) {
  BoundedFifo<int> fifo(3);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(fifo.push(i));
  EXPECT_TRUE(fifo.full());
  EXPECT_FALSE(fifo.push(99));  // refused, not overwritten
  int v = -1;
  ASSERT_TRUE(fifo.pop(v));
  EXPECT_EQ(v, 0);
  EXPECT_TRUE(fifo.push(3));  // wraps around
  for (int want = 1; want <= 3; ++want) {
    ASSERT_TRUE(fifo.pop(v));
    EXPECT_EQ(v, want);
  }
  EXPECT_FALSE(fifo.pop(v));
}

TEST(EndpointInbox, WakerWakesOnNotifyAndOnStop) {
  Waker waker;
  std::atomic<bool> ready{false};
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ready = true;
    waker.notify();
  });
  EXPECT_TRUE(waker.waitFor(std::chrono::seconds(5), [&] { return ready.load(); }));
  t.join();
  EXPECT_FALSE(waker.waitFor(std::chrono::milliseconds(10), [] { return false; }));
  std::thread s([&] { waker.requestStop(); });
  s.join();
  EXPECT_TRUE(waker.stopRequested());
  // A stopped waker returns at once (pred still false).
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(waker.waitFor(std::chrono::seconds(5), [] { return false; }));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
}

namespace {
// Waits (bounded) until n threads wait on the waker.
bool untilWaiting(const Waker& waker, int n) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (waker.waiters() < n) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}
}  // namespace

// A notification the waiting loop's predicate rejects (a sample it is not waiting for)
// does not wake its thread; the one it accepts does.
TEST(EndpointInbox, WakerWakesOnlyWhenTheWaitersPredicateHolds) {
  Waker waker;
  std::atomic<int> stored{0};
  std::atomic<bool> result{false};
  std::thread loop([&] {
    result = waker.waitFor(std::chrono::seconds(20), [&] { return stored.load() >= 3; });
  });
  ASSERT_TRUE(untilWaiting(waker, 1));
  for (int i = 1; i <= 2; ++i) {
    stored = i;
    waker.notify();
  }
  EXPECT_EQ(waker.wakes(), 0u);
  EXPECT_EQ(waker.waiters(), 1);  // still waiting
  stored = 3;
  waker.notify();
  loop.join();
  EXPECT_TRUE(result.load());
  EXPECT_EQ(waker.wakes(), 1u);
  EXPECT_EQ(waker.notifications(), 3u);
  EXPECT_EQ(waker.waiters(), 0);
  waker.notify();  // nobody waits: counted, wakes nothing
  EXPECT_EQ(waker.wakes(), 1u);
}

// With two waiting threads (or a wait_any) every notification wakes: one registered
// predicate cannot speak for another thread.
TEST(EndpointInbox, WakerWakesEveryWaiterWhenMoreThanOneWaits) {
  Waker waker;
  std::atomic<bool> go{false};
  std::atomic<int> woken{0};
  std::thread a([&] {
    if (waker.waitFor(std::chrono::seconds(20), [&] { return go.load(); })) ++woken;
  });
  ASSERT_TRUE(untilWaiting(waker, 1));
  std::thread b([&] {
    if (waker.waitAny(std::chrono::seconds(20))) ++woken;
  });
  ASSERT_TRUE(untilWaiting(waker, 2));
  go = true;
  waker.notify();
  a.join();
  b.join();
  EXPECT_EQ(woken.load(), 2);
  EXPECT_EQ(waker.waiters(), 0);
}

TEST(Conversions, RoundTripsEveryField) {
  uvms::plant::State x;
  x.q << 1.5, -2.25, 0.125, -0.75;
  x.qd << 0.1, 0.2, -0.3, 0.4;
  const Stamp stamp{4, 1234, 12.34};
  uvms::PlantState ps;
  toIdl(x, stamp, ps);
  EXPECT_EQ(ps.vehicle_id(), 4u);
  EXPECT_EQ(ps.step(), 1234u);
  EXPECT_DOUBLE_EQ(ps.t(), 12.34);
  uvms::plant::State back;
  fromIdl(ps, back);
  EXPECT_EQ(back.q, x.q);
  EXPECT_EQ(back.qd, x.qd);
  EXPECT_EQ(stampOf(ps).step, stamp.step);

  uvms::control::Reference r;
  r.q << 1, 2, 3, 4;
  r.qd << 5, 6, 7, 8;
  r.qdd << 9, 10, 11, 12;
  uvms::Reference ri;
  toIdl(r, stamp, ri);
  uvms::control::Reference r2;
  fromIdl(ri, r2);
  EXPECT_EQ(r2.q, r.q);
  EXPECT_EQ(r2.qd, r.qd);
  EXPECT_EQ(r2.qdd, r.qdd);

  uvms::rmpf::Compensation c;
  c.delta_est << 1, -1, 2, -2;
  c.rho << 0.1, 0.2, 0.3, 0.4;
  c.u_fuzzy << 3, 4, 5, 6;
  c.total = c.delta_est + c.u_fuzzy;
  uvms::Compensation ci;
  toIdl(c, 0.5, stamp, ci);
  EXPECT_DOUBLE_EQ(ci.weight(), 0.5);
  uvms::rmpf::Compensation c2;
  fromIdl(ci, c2);
  EXPECT_EQ(c2.delta_est, c.delta_est);
  EXPECT_EQ(c2.rho, c.rho);
  EXPECT_EQ(c2.u_fuzzy, c.u_fuzzy);
  EXPECT_EQ(c2.total, c.total);

  uvms::rmpf::ControlOutput o;
  o.tau << 10, 20, 30, 40;
  o.tau_mpc << 11, 21, 31, 41;
  o.weight = 0.25;
  uvms::ActuatorCommand cmd;
  toIdl(o, uvms::MODE_RMPF, "mpc", stamp, cmd);
  EXPECT_EQ(commandTau(cmd), o.tau);
  EXPECT_EQ(toVec4(cmd.tau_mpc()), o.tau_mpc);
  EXPECT_EQ(cmd.mode(), uvms::MODE_RMPF);
  EXPECT_DOUBLE_EQ(cmd.weight(), 0.25);
  EXPECT_STREQ(cmd.source().c_str(), "mpc");

  uvms::DisturbanceApplied d;
  const uvms::plant::Vec4 f(1, 2, 3, 4);
  toIdl(f, 2, stamp, d);
  EXPECT_EQ(disturbanceForce(d), f);
  EXPECT_EQ(d.active(), 2u);
}

TEST(Conversions, ModeNames) {
  for (auto m : {uvms::MODE_MPC, uvms::MODE_RMPF, uvms::MODE_HOLD}) {
    uvms::Mode back = uvms::MODE_HOLD;
    ASSERT_TRUE(modeFromString(toString(m), back));
    EXPECT_EQ(back, m);
  }
  uvms::Mode unused = uvms::MODE_MPC;
  EXPECT_FALSE(modeFromString("fuzzy", unused));
}

// A FIFO smaller than the burst: the listener leaves the rest in DDS and pop() refills, so
// every sample arrives once and in order (the lockstep guarantee), with no deadlock.
TEST(EndpointReader, SmallFifoKeepsOrderAndLosesNothing) {
  Participant participant(unitParticipant(static_cast<std::uint32_t>(uvms::testing::domain()), "uvms_unit"));
  Waker waker;
  Reader<uvms::PlantState> reader(participant, kPlantStateTopic, {4, &waker, 1});
  Writer<uvms::PlantState> writer(participant, kPlantStateTopic);
  ASSERT_TRUE(writer.waitForMatched(1, std::chrono::seconds(10)));
  constexpr int kCount = 40;
  std::thread producer([&] {
    for (int k = 0; k < kCount; ++k) {
      uvms::PlantState s;
      s.vehicle_id(2);
      s.step(static_cast<std::uint64_t>(k));
      s.q({1.0 * k, 0, 0, 0});
      writer.write(s);
    }
  });
  for (int k = 0; k < kCount; ++k) {
    uvms::PlantState got;
    ASSERT_TRUE(waker.waitFor(std::chrono::seconds(5), [&] { return reader.queued() > 0; }))
        << "stalled after " << k;
    EXPECT_LE(reader.queued(), 4u);
    ASSERT_TRUE(reader.pop(got));
    EXPECT_EQ(got.step(), static_cast<std::uint64_t>(k));
    EXPECT_DOUBLE_EQ(got.q()[0], 1.0 * k);
    if (k % 7 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // lag
  }
  producer.join();
  EXPECT_EQ(writer.failures(), 0u);
  EXPECT_EQ(reader.counters().received, static_cast<std::uint64_t>(kCount));
  uvms::PlantState last;
  ASSERT_TRUE(reader.latest(2, last));
  EXPECT_EQ(last.step(), static_cast<std::uint64_t>(kCount - 1));
}

// Lockstep readers take eagerly into a FIFO far deeper than the DDS history (256): a
// consumer that is not popping must not fill the DDS history, because a full KEEP_ALL
// reader history refuses every sample and the heartbeat-driven resends become a storm
// (docs/qos.md, "the second hang"). 1000 samples with nobody popping: all queued, the
// writer never refused or blocked long enough to fail.
TEST(EndpointReader, LockstepFifoKeepsTheDdsHistoryFromFilling) {
  Participant participant(unitParticipant(static_cast<std::uint32_t>(uvms::testing::domain()), "uvms_unit"));
  Waker waker;
  Reader<uvms::PlantState> reader(participant, kPlantStateTopic, {kLockstepFifo, &waker, 1});
  Writer<uvms::PlantState> writer(participant, kPlantStateTopic);
  ASSERT_TRUE(writer.waitForMatched(1, std::chrono::seconds(10)));
  constexpr int kCount = 1000;
  static_assert(kCount > 256 && kCount < static_cast<int>(kLockstepFifo));
  for (int k = 0; k < kCount; ++k) {
    uvms::PlantState s;
    s.vehicle_id(1);
    s.step(static_cast<std::uint64_t>(k));
    ASSERT_TRUE(writer.write(s)) << "refused at " << k;
  }
  EXPECT_EQ(writer.failures(), 0u);
  ASSERT_TRUE(waker.waitFor(std::chrono::seconds(10),
                             [&] { return reader.queued() == static_cast<std::size_t>(kCount); }))
      << "queued " << reader.queued();
  for (int k = 0; k < kCount; ++k) {
    uvms::PlantState got;
    ASSERT_TRUE(reader.pop(got));
    EXPECT_EQ(got.step(), static_cast<std::uint64_t>(k));
  }
}

// A lossless writer's end-of-run wait: two flow-control windows at the loop's pace, 5 s at
// least; a pace that is not a positive number changes nothing.
TEST(EndpointWriter, LosslessFlushAllowsTwoWindowsAtTheLoopsPaceAndFiveSecondsAtLeast) {
  EXPECT_DOUBLE_EQ(detail::flushAllowanceS(256.0), 5.0);  // no loop has ended yet
  detail::noteLoopPace(0.06);                              // 64 vehicles: 60 ms a step
  EXPECT_DOUBLE_EQ(detail::flushAllowanceS(256.0), 2.0 * 256.0 * 0.06);
  detail::noteLoopPace(std::nan(""));
  detail::noteLoopPace(-1.0);
  detail::noteLoopPace(0.0);
  EXPECT_DOUBLE_EQ(detail::flushAllowanceS(256.0), 2.0 * 256.0 * 0.06);
  detail::noteLoopPace(300e-6);  // one vehicle: 300 us a step
  EXPECT_DOUBLE_EQ(detail::flushAllowanceS(256.0), 5.0);
}

// The participant-id choice that keeps a restarted process off its dead predecessor's SHM
// ports (participant_slot.hpp). Port files are faked in a scratch directory.
TEST(ParticipantSlot, PortNumbersFollowTheRtpsFormula) {
  const PortNumbers ports;
  EXPECT_EQ(ports.metatraffic(121, 2), 37664u);  // 7400 + 250 * 121 + 10 + 2 * 2
  EXPECT_EQ(ports.user(121, 2), 37665u);
  EXPECT_EQ(ports.metatraffic(0, 0), 7410u);
}

TEST(ParticipantSlot, SkipsIdsWhosePortsALiveProcessMaps) {
  const std::string dir = ::testing::TempDir() + "/slot_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const PortNumbers ports;
  const auto touch = [&](std::uint32_t port) {
    std::ofstream(dir + "/fastrtps_port" + std::to_string(port)) << "x";
  };
  const auto none = [](int) { return false; };
  EXPECT_EQ(unusedParticipantId(7, ports, dir, {}, none), 0);
  // Files of ids 0 and 1 exist. Mapped by nobody (a finished run's leftovers): reusable.
  for (std::uint32_t id : {0u, 1u}) touch(ports.metatraffic(7, id)), touch(ports.user(7, id));
  EXPECT_EQ(unusedParticipantId(7, ports, dir, {}, none), 0);
  // Id 0's user port is mapped by a live peer (its owner was just killed), id 1's
  // metatraffic port too: the first free id is 2.
  const std::set<std::string> mapped = {"fastrtps_port" + std::to_string(ports.user(7, 0)),
                                        "fastrtps_port" + std::to_string(ports.metatraffic(7, 1))};
  EXPECT_EQ(unusedParticipantId(7, ports, dir, mapped, none), 2);
  // A name that is mapped but has no file here (another /dev/shm) does not block.
  EXPECT_EQ(unusedParticipantId(7, ports, dir, {"fastrtps_port" + std::to_string(ports.user(7, 5))}, none), 0);
  // busy() (this process's ids, a UDP port in use) is honoured.
  EXPECT_EQ(unusedParticipantId(7, ports, dir, mapped, [](int id) { return id == 2; }), 3);
  // Nothing free in the domain's range: -1, and the range ends before domain 8's ports.
  int asked = 0;
  EXPECT_EQ(unusedParticipantId(7, ports, dir, {}, [&](int) { return ++asked, true; }), -1);
  EXPECT_EQ(ports.user(7, static_cast<std::uint32_t>(asked - 1)) < ports.base + ports.domain_gain * 8, true);
  EXPECT_GE(ports.user(7, static_cast<std::uint32_t>(asked)), ports.base + ports.domain_gain * 8);
  std::filesystem::remove_all(dir);
}

// The launcher's domain choice (tools/launch runDomain): a domain is in use while a live
// process holds a claim, maps one of its SHM ports, or binds its id-0 UDP port.
TEST(ParticipantSlot, ADomainIsInUseWhileALiveParticipantHoldsIt) {
  const std::string dir = ::testing::TempDir() + "/inuse_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  PortNumbers ports;
  ports.base = 41000;  // ports nothing else on the host uses
  EXPECT_FALSE(domainInUse(dir, 5, ports, {}));
  // A claim of a killed process (file left, no lock) does not count; a held one does.
  std::ofstream(dir + "/uvms_participant_5_1.lock") << "";
  EXPECT_FALSE(domainInUse(dir, 5, ports, {}));
  const ParticipantClaim claim = claimParticipantId(dir, 5, 2);
  ASSERT_GE(claim.fd, 0);
  EXPECT_TRUE(domainInUse(dir, 5, ports, {}));
  EXPECT_FALSE(domainInUse(dir, 6, ports, {}));  // another domain's claim
  releaseParticipantClaim(claim);
  EXPECT_FALSE(domainInUse(dir, 5, ports, {}));
  // A mapped SHM port of the domain counts; one of the next domain does not.
  EXPECT_TRUE(domainInUse(dir, 5, ports, {"fastrtps_port" + std::to_string(ports.user(5, 7))}));
  EXPECT_FALSE(domainInUse(dir, 5, ports, {"fastrtps_port" + std::to_string(ports.metatraffic(6, 0))}));
  // A UDP-only participant (id 0's metatraffic port bound).
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(ports.metatraffic(5, 0)));
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  EXPECT_TRUE(domainInUse(dir, 5, ports, {}));
  ::close(fd);
  EXPECT_FALSE(domainInUse(dir, 5, ports, {}));
  std::filesystem::remove_all(dir);
}

TEST(ParticipantSlot, ParticipantsOfOneProcessOverShmGetDistinctIds) {
  const auto domain = static_cast<std::uint32_t>(uvms::testing::domain());
  Participant a(unitParticipant(domain, "uvms_unit_a"));
  Participant b(unitParticipant(domain, "uvms_unit_b"));
  EXPECT_GE(a.chosenParticipantId(), 0);
  EXPECT_GE(b.chosenParticipantId(), 0);
  EXPECT_NE(a.chosenParticipantId(), b.chosenParticipantId());
}

// Two processes starting at the same moment can both find the same id free; the flock
// claim makes one of them skip it. flock conflicts between open file descriptions, so one process shows it too.
TEST(ParticipantSlot, AClaimedIdIsRefusedUntilReleasedAndLeavesNoFile) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("uvms_claim_" + std::to_string(getpid()))).string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const ParticipantClaim first = claimParticipantId(dir, 5, 3);
  ASSERT_GE(first.fd, 0);
  EXPECT_EQ(claimParticipantId(dir, 5, 3).fd, -1);  // held
  const ParticipantClaim other = claimParticipantId(dir, 5, 4);  // another id is free
  EXPECT_GE(other.fd, 0);
  const ParticipantClaim other_domain = claimParticipantId(dir, 6, 3);
  EXPECT_GE(other_domain.fd, 0);
  releaseParticipantClaim(first);
  EXPECT_FALSE(std::filesystem::exists(first.path));  // a normal end leaves nothing behind
  const ParticipantClaim again = claimParticipantId(dir, 5, 3);
  EXPECT_GE(again.fd, 0);
  // A claim file whose holder died (its lock gone, the file left): removed; a held one is not.
  std::ofstream(dir + "/uvms_participant_5_9.lock") << "";
  const auto removed = removeStaleClaims(dir, 5);
  EXPECT_EQ(removed, std::vector<std::string>{"uvms_participant_5_9.lock"});
  EXPECT_TRUE(std::filesystem::exists(again.path));
  EXPECT_TRUE(std::filesystem::exists(other.path));
  for (const auto& c : {other, other_domain, again}) releaseParticipantClaim(c);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  // A directory we cannot write: no claim, and no refusal either.
  EXPECT_EQ(claimParticipantId(dir + "/missing", 5, 3).fd, -2);
  std::filesystem::remove_all(dir);
}

// Sink mode: every sample goes to the sink in the DDS thread, once, in order, with its
// arrival time; none is left in DDS.
TEST(EndpointReader, SinkModeHandsEverySampleOverOnceInOrder) {
  Participant participant(unitParticipant(static_cast<std::uint32_t>(uvms::testing::domain()), "uvms_unit"));
  std::mutex m;
  std::vector<std::uint64_t> steps;
  std::int64_t last_arrival = 0;
  bool arrivals_monotonic = true;
  std::vector<WriterId> writers;  // the sink is told each sample's writer (its GUID)
  Reader<uvms::PlantState> reader(participant, kPlantStateTopic,
                                  [&](const uvms::PlantState& s, std::int64_t t, const WriterId& w) {
                                    std::lock_guard<std::mutex> lock(m);
                                    steps.push_back(s.step());
                                    arrivals_monotonic = arrivals_monotonic && t >= last_arrival;
                                    last_arrival = t;
                                    if (writers.empty() || writers.back() != w) writers.push_back(w);
                                  });
  Writer<uvms::PlantState> writer(participant, kPlantStateTopic);
  ASSERT_TRUE(writer.waitForMatched(1, std::chrono::seconds(10)));
  constexpr int kCount = 500;
  for (int k = 0; k < kCount; ++k) {
    uvms::PlantState s;
    s.vehicle_id(1);
    s.step(static_cast<std::uint64_t>(k));
    ASSERT_TRUE(writer.write(s));
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(m);
      if (steps.size() >= static_cast<std::size_t>(kCount) || std::chrono::steady_clock::now() > deadline) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::lock_guard<std::mutex> lock(m);
  ASSERT_EQ(steps.size(), static_cast<std::size_t>(kCount));
  for (int k = 0; k < kCount; ++k) EXPECT_EQ(steps[static_cast<std::size_t>(k)], static_cast<std::uint64_t>(k));
  EXPECT_TRUE(arrivals_monotonic);
  ASSERT_EQ(writers.size(), 1u);  // one writer, named on every sample
  EXPECT_TRUE(writers[0].known());
  EXPECT_EQ(reader.counters().received, static_cast<std::uint64_t>(kCount));
  EXPECT_EQ(reader.native()->get_unread_count(), 0u);
}
