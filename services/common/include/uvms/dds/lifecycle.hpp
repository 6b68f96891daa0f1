#pragma once
/// @file Service lifecycle: logging, signals, configure -> run -> stop.
///
/// A service executable is `int main(int c, char** v) { return uvms::dds::run_service(c, v,
/// "mpc", [] { return std::make_unique<MpcService>(); }); }`. run_service blocks SIGINT and
/// SIGTERM before any thread exists (Fast DDS threads inherit the mask), turns them into a
/// stop request on a Waker, parses the common options, reads the JSON config, creates the
/// participant, then calls Service::configure and Service::run, and finally destroys the
/// service (its writers/readers) before the participant.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <uvms/dds/inbox.hpp>
#include <uvms/dds/participant.hpp>

namespace uvms::dds {

/// Invalid configuration; what() is one line naming the offending key.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Sets the default spdlog logger's level: `level` if not empty, else $UVMS_LOG_LEVEL,
/// else "info". Names: trace, debug, info, warn, error, critical, off. Throws ConfigError
/// on an unknown name. Pattern carries the service name.
void setup_logging(const std::string& service, const std::string& level);

/// Blocks SIGINT/SIGTERM in the calling thread (and every thread it creates later); a
/// watcher thread waits for them and calls waker.request_stop(). Construct it first in main.
class SignalWatcher {
 public:
  explicit SignalWatcher(Waker& waker);
  ~SignalWatcher();
  SignalWatcher(const SignalWatcher&) = delete;
  SignalWatcher& operator=(const SignalWatcher&) = delete;
  /// The signal that requested the stop, 0 if none.
  int signal_received() const { return signal_.load(); }

 private:
  Waker& waker_;
  std::atomic<bool> quit_{false};
  std::atomic<int> signal_{0};
  std::thread thread_;
};

/// Options every service takes on its command line.
struct CommonOptions {
  std::string config_file;  ///< --config: JSON file (optional; {} when absent)
  std::string qos_file;     ///< --qos: XML profiles (see ParticipantOptions::qos_file)
  std::string log_level;    ///< --log-level (else $UVMS_LOG_LEVEL, else info)
  std::uint32_t domain_id = 0;   ///< --domain (else $UVMS_DDS_DOMAIN, else 0)
  std::uint32_t vehicle_id = 1;  ///< --vehicle: key of every sample this service writes
};

/// What a service sees while configuring and running.
struct ServiceContext {
  std::string name;
  CommonOptions options;
  nlohmann::json config;  ///< the parsed --config file ({} when none)
  Participant* participant = nullptr;
  Waker* waker = nullptr;
  bool stop_requested() const { return waker->stop_requested(); }
};

/// A DDS service: create endpoints and validate config in configure(), loop in run().
class Service {
 public:
  virtual ~Service() = default;
  /// Validates ctx.config (throw ConfigError with one line) and creates writers/readers.
  virtual void configure(ServiceContext& ctx) = 0;
  /// Runs until ctx.stop_requested() (or the work is done); returns the exit code.
  virtual int run(ServiceContext& ctx) = 0;
};

/// Runs a service: exit code 0 on a clean stop, 1 on a runtime error, 2 on bad usage or
/// configuration, 3 when DDS cannot be set up. Every failure is logged as one line.
int run_service(int argc, char** argv, const std::string& name,
                const std::function<std::unique_ptr<Service>()>& make);

/// JSON helpers that fail with a one-line ConfigError naming the key.
template <class T>
T require(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) throw ConfigError(std::string("missing '") + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw ConfigError(std::string("'") + key + "' has the wrong type (" + j.at(key).dump() + ")");
  }
}
template <class T>
T value_or(const nlohmann::json& j, const char* key, const T& fallback) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  return require<T>(j, key);
}

}  // namespace uvms::dds
