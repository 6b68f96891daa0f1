#include <uvms/runtime/join.hpp>

#include <algorithm>
#include <stdexcept>

#include <uvms/runtime/time.hpp>

namespace uvms::runtime {

void Join::need(InputBase& in, std::function<bool(std::uint64_t)> needed, Staleness rt) {
  // Real time: the first step is the newest state's, wherever the loop is (a late start or
  // a restart joins a running loop).
  if (clock_ == ClockMode::kRealtime) in.followNewest(step_ns_);
  if (n_steps_ > 0) in.setLastStep(n_steps_);  // the final state N ends the run
  needs_.push_back(Need{&in, std::move(needed), rt, Uses{}, false, false});
}

const Join::Uses& Join::uses(const InputBase& in) const {
  for (const auto& n : needs_)
    if (n.input == &in) return n.uses;
  throw std::logic_error("Join::uses: " + in.name() + " is not a declared input");
}

std::int64_t Join::advance(std::int64_t now, bool blocked, const std::function<void(std::uint64_t)>& fn) {
  if (blocked) return 0;
  return clock_ == ClockMode::kLockstep ? advanceLockstep(now, fn) : advanceRealtime(now, fn);
}

void Join::run(std::uint64_t k, std::int64_t ready_ns, std::int64_t now, const std::function<void(std::uint64_t)>& fn) {
  const std::int64_t t0 = monoNs();
  fn(k);
  const std::int64_t t1 = monoNs();
  compute_.add(usBetween(t0, t1));
  if (ready_ns > 0) latency_.add(usBetween(ready_ns, t1));
  if (last_step_ns_ > 0) period_.add(usBetween(last_step_ns_, t1));
  last_step_ns_ = t1;
  ++steps_;
  next_ = k + 1;
  for (auto& n : needs_) n.input->setFloor(next_, now);
}

std::int64_t Join::advanceLockstep(std::int64_t now, const std::function<void(std::uint64_t)>& fn) {
  while (n_steps_ == 0 || next_ < n_steps_) {
    const std::uint64_t k = next_;
    for (const auto& b : bounds_)
      if (!b.holds(k)) return 0;
    std::int64_t ready = 0;  // the arrival of the input that completed the step
    for (auto& n : needs_) {
      if (n.needed && !n.needed(k)) {
        n.input->use(k, InputBase::Use::kNone);
        continue;
      }
      if (!n.input->has(k)) return 0;
      ready = std::max(ready, n.input->arrival(k));
    }
    for (auto& n : needs_) {
      if (n.needed && !n.needed(k)) continue;
      n.input->use(k, InputBase::Use::kExact);
      ++n.uses.exact;
    }
    run(k, ready, now, fn);
  }
  return 0;
}

std::int64_t Join::advanceRealtime(std::int64_t now, const std::function<void(std::uint64_t)>& fn) {
  if (trigger_ == nullptr) throw std::logic_error("Join: real time needs a trigger input");
  const std::int64_t t = trigger_->newest();
  if (t < 0 || static_cast<std::uint64_t>(t) < next_) return 0;  // nothing new to do
  const auto k = static_cast<std::uint64_t>(t);
  if (!pending_ || pending_step_ != k) {
    if (pending_ && pending_step_ < k) {
      ++superseded_;
      // Whatever it waited for did not come within a period: wait for it precisely now.
      for (auto& n : needs_)
        if (n.input != trigger_ && n.rt.wait_ns > 0 && !n.input->has(pending_step_)) n.late = true;
    }
    pending_ = true;
    pending_step_ = k;
    pending_since_ = trigger_->arrival(k) > 0 ? trigger_->arrival(k) : now;
  }
  bool waiting = false;
  std::int64_t deadline = 0;  // the earliest precise deadline of the inputs waited for
  for (auto& n : needs_) {
    if (n.input == trigger_) continue;
    if (n.needed && !n.needed(k)) continue;
    if (n.input->has(k)) continue;
    if (n.rt.wait_ns > 0 && now < pending_since_ + n.rt.wait_ns) {
      // Waiting for it. Armed precisely only when it was late before: on time it comes
      // before its deadline and runs the step itself, and arming costs a wake-up.
      waiting = true;
      if (n.late) deadline = deadline == 0 ? pending_since_ + n.rt.wait_ns : std::min(deadline, pending_since_ + n.rt.wait_ns);
      continue;
    }
    const std::int64_t newest = n.input->newest();
    const bool usable = newest >= 0 && k - std::min<std::uint64_t>(k, static_cast<std::uint64_t>(newest)) <= n.rt.max_age;
    if (!usable && !n.rt.optional) return 0;  // cannot run without it: its next sample will tell
  }
  if (waiting) return deadline;
  // Every input is decided: run step k.
  for (auto& n : needs_) {
    if (n.input == trigger_) {
      n.input->use(k, InputBase::Use::kExact);
      ++n.uses.exact;
      continue;
    }
    if (n.needed && !n.needed(k)) {
      n.input->use(k, InputBase::Use::kNone);
      continue;
    }
    const bool waited = n.rt.wait_ns > 0 && now > pending_since_;
    if (n.input->has(k)) {
      n.input->use(k, InputBase::Use::kExact);
      ++n.uses.exact;
      if (waited && n.input->arrival(k) > pending_since_) ++n.uses.waited;
      n.late = false;
      n.absent = false;
      continue;
    }
    if (n.rt.wait_ns > 0) n.late = true;
    const std::int64_t newest = n.input->newest();
    if (newest >= 0 && k - std::min<std::uint64_t>(k, static_cast<std::uint64_t>(newest)) <= n.rt.max_age) {
      n.input->use(k, InputBase::Use::kOlder);
      ++n.uses.older;
      n.absent = false;
    } else {
      n.input->use(k, InputBase::Use::kNone);
      ++n.uses.none;
      if (!n.absent) ++n.uses.episodes;
      n.absent = true;
    }
  }
  pending_ = false;
  run(k, pending_since_, now, fn);
  return 0;
}

std::string Join::waitingFor() const {
  std::string out;
  if (n_steps_ > 0 && next_ >= n_steps_) return out;
  for (const auto& n : needs_) {
    if (n.needed && !n.needed(next_)) continue;
    if (!n.input->has(next_)) out += (out.empty() ? "" : " ") + n.input->name();
  }
  if (clock_ == ClockMode::kLockstep)
    for (const auto& b : bounds_)
      if (!b.holds(next_)) out += (out.empty() ? "" : " ") + b.input->name() + "(" + std::to_string(next_ - b.lag) + ")";
  return out;
}

std::string Join::newestSteps() const {
  std::string out;
  for (const auto& n : needs_)
    out += (out.empty() ? "" : ", ") + n.input->name() + " " + std::to_string(n.input->newest());
  return out;
}

nlohmann::json Join::json() const {
  nlohmann::json inputs = nlohmann::json::object();
  for (const auto& n : needs_) {
    nlohmann::json j = n.input->json();
    j["exact"] = n.uses.exact;
    j["older"] = n.uses.older;
    j["none"] = n.uses.none;
    j["waited"] = n.uses.waited;
    j["newest_step"] = n.input->newest();
    inputs[n.input->name()] = j;
  }
  return {{"steps", steps_},
          {"next_step", next_},
          {"superseded", superseded_},
          {"inputs", inputs},
          {"compute_us", compute_.json()},
          {"latency_us", latency_.json()},
          {"period_us", period_.json()}};
}

}  // namespace uvms::runtime
