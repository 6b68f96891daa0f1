#pragma once
/// @file One process serving several vehicles (`--vehicles N` of every service and of the
/// recorder; docs/performance.md, "Several vehicles in one domain").
///
/// One DomainParticipant per process, one vehicle view of it per vehicle (its own
/// vehicle-partition Publisher/Subscriber, Participant(host, vehicle)), and one thread per
/// vehicle running the unchanged single-vehicle service loop with its own Waker, so a
/// listener of vehicle 3 wakes only vehicle 3's loop. What it saves against one process per
/// vehicle: 7 participants instead of 7 N (discovery traffic and Fast DDS's own threads grow
/// with the participant count), and the processes' fixed memory.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <uvms/dds/inbox.hpp>

namespace uvms::dds {

/// Largest --vehicles of one process.
inline constexpr int kMaxHostedVehicles = 256;

/// pattern with every "{id}" replaced by id (the per-vehicle --out / --csv of a host).
std::string for_vehicle(const std::string& pattern, std::uint32_t id);

/// "" when option (e.g. "--out") may serve `vehicles` vehicles: 1..kMaxHostedVehicles, and
/// with more than one, value must hold "{id}" (each vehicle writes its own files). Else the
/// one-line error naming the option and what is allowed.
std::string check_hosted(const std::string& option, const std::string& value, int vehicles);

/// Tags every log line of the calling thread with " v<id>" after the service name (the
/// pattern of setup_logging); nullopt-like: tag_log_vehicle(false, 0) clears it.
void tag_log_vehicle(bool on, std::uint32_t id);

/// One Waker per vehicle, made before the endpoints that notify it.
std::vector<std::unique_ptr<Waker>> make_wakers(std::size_t n);

/// Runs body(i, *wakers[i]) for each vehicle i, each in its own thread, tagging
/// the thread's log lines with vehicle first_id + i. A stop of `process` (SIGINT/SIGTERM)
/// is passed on to every vehicle; so is the first non-zero exit of a body (logged), because
/// the other processes of that vehicle would wait for it for ever. Returns the first
/// non-zero code in vehicle order, else 0. An exception in a body counts as exit 1.
int run_vehicle_threads(Waker& process, const std::vector<std::unique_ptr<Waker>>& wakers,
                        std::uint32_t first_id,
                        const std::function<int(std::size_t, Waker&)>& body);

}  // namespace uvms::dds
