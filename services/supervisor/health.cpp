#include "health.hpp"

#include <algorithm>
#include <cmath>

namespace uvms::supervisor {

HealthTable::HealthTable(std::vector<Expected> services, HealthWindows windows)
    : windows_(windows) {
  entries_.reserve(services.size());
  for (auto& s : services) {
    Entry e;
    e.expected = std::move(s);
    entries_.push_back(std::move(e));
  }
}

HealthTable::Entry* HealthTable::find(const std::string& service) {
  for (auto& e : entries_)
    if (e.expected.name == service) return &e;
  return nullptr;
}

void HealthTable::heard(const std::string& service, std::int64_t now, std::uint64_t step,
                        ::uvms::ServiceState state, const std::string& detail) {
  Entry* e = find(service);
  if (e == nullptr) return;  // not one we supervise (a tool, another helper's service)
  if (!e->heard || step != e->step) e->step_changed_ns = now;
  e->heard = true;
  e->last_heard_ns = now;
  e->step = step;
  e->state = state;
  e->detail = detail;
}

void HealthTable::writersAlive(const std::string& service, int alive) {
  if (Entry* e = find(service)) e->writers_alive = alive;
}

void HealthTable::loopStats(const ::uvms::LoopStats& stats) {
  if (Entry* e = find(std::string(stats.service().c_str()))) {
    e->stats = stats;
    e->have_stats = true;
  }
}

void HealthTable::tracking(std::uint64_t step, const std::array<double, 4>& q,
                           const std::array<double, 4>& q_ref) {
  for (std::size_t i = 0; i < 4; ++i) {
    const double d = std::abs(q[i] - q_ref[i]);
    err_[i] = d;
    // A NaN never becomes the maximum silently: it is reported as NaN.
    if (!(d <= err_max_[i])) err_max_[i] = d;
  }
  err_step_ = step;
  ++checks_;
}

void HealthTable::plantStep(std::int64_t now, std::uint64_t step) {
  if (!plant_seen_ || step != plant_step_) plant_changed_ns_ = now;
  plant_seen_ = true;
  plant_step_ = step;
}

void HealthTable::evaluate(std::int64_t now, ::uvms::HealthStatus& out) {
  // The loop runs while plant states advance; a service of a paused loop is not "stalled".
  const bool loop_running = plant_seen_ && now - plant_changed_ns_ <= windows_.progress_ns;
  out.step(plant_step_);
  out.tracking_error(err_);
  out.tracking_error_max(err_max_);
  out.service().clear();
  out.alive().clear();
  out.progressing().clear();
  out.state().clear();
  out.service_step().clear();
  out.silent_s().clear();
  out.losses().clear();
  out.loop_steps().clear();
  out.late().clear();
  out.missing().clear();
  out.deadline_misses().clear();
  out.latency_p99_us().clear();
  out.rejected().clear();
  out.detail().clear();
  bool all = true;
  unhealthy_.clear();
  for (Entry& e : entries_) {
    if (e.expected.optional && !e.heard) continue;
    bool alive = false;
    std::string why;
    if (!e.heard) {
      why = "never heard";
    } else if (e.expected.source == LivenessSource::kHeartbeat) {
      alive = now - e.last_heard_ns <= windows_.alive_ns && e.state != ::uvms::SERVICE_STOPPING;
      if (!alive) why = e.state == ::uvms::SERVICE_STOPPING ? "stopped" : "heartbeat lost";
    } else {
      alive = e.writers_alive > 0;
      if (!alive) why = "liveliness lost";
    }
    const bool progressing =
        alive && (!loop_running || now - e.step_changed_ns <= windows_.progress_ns);
    if (alive && !progressing) why = "no progress";
    if (e.was_alive && !alive) ++e.losses;
    e.was_alive = alive;
    const std::string detail = why.empty() ? e.detail : why;
    // A service that said it stopped after the end of the run is not a fault.
    const bool healthy = progressing || (e.heard && e.state == ::uvms::SERVICE_STOPPING);
    if (!healthy) {
      all = false;
      unhealthy_ += (unhealthy_.empty() ? "" : ", ") + e.expected.name + " (" + detail + ")";
    }
    if (out.service().size() >= 8) continue;  // the IDL bound
    out.service().push_back(e.expected.name.substr(0, 31).c_str());
    out.alive().push_back(alive);
    out.progressing().push_back(progressing);
    out.state().push_back(static_cast<std::uint32_t>(e.state));
    out.service_step().push_back(e.step);
    out.silent_s().push_back(e.heard ? static_cast<double>(now - e.last_heard_ns) * 1e-9 : -1.0);
    out.losses().push_back(e.losses);
    out.loop_steps().push_back(e.have_stats ? e.stats.steps() : 0);
    out.late().push_back(e.have_stats ? e.stats.late() : 0);
    out.missing().push_back(e.have_stats ? e.stats.missing() : 0);
    out.deadline_misses().push_back(e.have_stats ? e.stats.deadline_misses() : 0);
    out.latency_p99_us().push_back(e.have_stats ? e.stats.latency_p99_us() : 0.0);
    out.rejected().push_back(e.have_stats ? e.stats.rejected() : 0);
    out.detail().push_back(detail.substr(0, 127).c_str());
  }
  out.all_alive(all);
}

}  // namespace uvms::supervisor
