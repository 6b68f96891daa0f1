#include <uvms/dds/vehicle_host.hpp>

#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "log_tag.hpp"

namespace uvms::dds {

std::string for_vehicle(const std::string& pattern, std::uint32_t id) {
  static const std::string kKey = "{id}";
  std::string out = pattern;
  const std::string value = std::to_string(id);
  for (std::size_t at = out.find(kKey); at != std::string::npos; at = out.find(kKey, at + value.size()))
    out.replace(at, kKey.size(), value);
  return out;
}

std::string check_hosted(const std::string& option, const std::string& value, int vehicles) {
  if (vehicles < 1 || vehicles > kMaxHostedVehicles)
    return "--vehicles: must be 1.." + std::to_string(kMaxHostedVehicles) + " (got " +
           std::to_string(vehicles) + ")";
  if (vehicles > 1 && value.find("{id}") == std::string::npos)
    return option + ": must contain {id} when --vehicles > 1, so each vehicle writes its own "
                    "files (got '" + value + "')";
  return "";
}

void tag_log_vehicle(bool on, std::uint32_t id) {
  detail::log_vehicle_tag() = on ? " v" + std::to_string(id) : std::string();
}

std::vector<std::unique_ptr<Waker>> make_wakers(std::size_t n) {
  std::vector<std::unique_ptr<Waker>> wakers;
  wakers.reserve(n);
  for (std::size_t i = 0; i < n; ++i) wakers.push_back(std::make_unique<Waker>());
  return wakers;
}

int run_vehicle_threads(Waker& process, const std::vector<std::unique_ptr<Waker>>& wakers,
                        std::uint32_t first_id,
                        const std::function<int(std::size_t, Waker&)>& body) {
  const std::size_t n = wakers.size();
  std::vector<int> codes(n, 0);
  std::atomic<std::size_t> done{0};
  std::atomic<bool> failed{false};
  std::vector<std::thread> threads;
  threads.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    threads.emplace_back([&, i] {
      const auto id = first_id + static_cast<std::uint32_t>(i);
      tag_log_vehicle(true, id);
      int code = 1;
      try {
        code = body(i, *wakers[i]);
      } catch (const std::exception& e) {
        spdlog::error("error: {}", e.what());
      }
      codes[i] = code;
      if (code != 0) failed.store(true);
      done.fetch_add(1);
      process.notify();
    });
  }
  // Wait for all to end, a stop request, or a failure; wait_for returns at once once a stop
  // is requested, so it is not called again after that.
  while (done.load() < n && !failed.load() && !process.stop_requested())
    process.wait_for(std::chrono::milliseconds(100),
                     [&] { return done.load() == n || failed.load(); });
  if (done.load() < n) {
    if (failed.load() && !process.stop_requested())
      spdlog::error("a vehicle of this process failed: stopping its other vehicles too");
    for (auto& w : wakers) w->request_stop();
  }
  for (auto& t : threads) t.join();
  for (int c : codes)
    if (c != 0) return c;
  return 0;
}

}  // namespace uvms::dds
