#include "planner.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <uvms/conversions/conversions.hpp>
#include <uvms/sim/mode_schedule.hpp>

namespace uvms::supervisor {

namespace {
double weightOf(::uvms::Mode mode) { return mode == ::uvms::MODE_RMPF ? 1.0 : 0.0; }
}  // namespace

Planner::Planner(std::vector<PlannedSwitch> plan, long blend_steps, std::uint64_t lookahead,
                 bool lockstep)
    : queue_(plan.begin(), plan.end()),
      blend_steps_(blend_steps),
      lookahead_(lookahead),
      lockstep_(lockstep) {
  applied_.reserve(64);
}

void Planner::put(const PlannedSwitch& first, std::uint64_t j) {
  const long s = static_cast<long>(first.step);
  const rmpf::BlendRamp before = cur_;
  const ::uvms::Mode mode_before = mode_;
  // Every switch of the same step, in order, exactly as the runner's while loop.
  while (!queue_.empty() && queue_.front().step == first.step) {
    const PlannedSwitch sw = queue_.front();
    queue_.pop_front();
    AppliedSwitch a;
    a.from = mode_;
    a.weight_from = cur_.at(s);
    cur_ = sim::rampAfterSwitch(cur_, s, weightOf(sw.mode), blend_steps_);
    mode_ = sw.mode;
    reason_ = sw.reason;
    a.what = sw;
    a.revealed_at = j;
    a.count = ++count_;
    applied_.push_back(a);
  }
  prev_ = before;
  prev_mode_ = mode_before;
}

int Planner::advance(std::uint64_t j) {
  current_ = std::max(current_, j);
  int revealed = 0;
  for (;;) {
    const bool pending = count_ > 0 && static_cast<std::uint64_t>(cur_.start_step) > current_;
    if (pending || queue_.empty() || queue_.front().step > current_ + lookahead_) break;
    put(queue_.front(), current_);
    ++revealed;
  }
  std::uint64_t valid = current_ + lookahead_;
  if (!queue_.empty()) valid = std::min(valid, queue_.front().step - 1);
  if (promised_any_) valid = std::max(valid, promised_);
  promised_ = valid;
  promised_any_ = true;
  return revealed;
}

std::uint64_t Planner::schedule(PlannedSwitch sw, double at_time, double dt) {
  std::uint64_t step = lockstep_ ? (promised_any_ ? promised_ + 1 : 0) : current_ + 1;
  if (count_ > 0) step = std::max(step, static_cast<std::uint64_t>(cur_.start_step) + 1);
  if (at_time >= 0.0) {
    const long at = sim::stepOfTime(at_time, dt);
    if (at > 0) step = std::max(step, static_cast<std::uint64_t>(at));
  }
  sw.step = step;
  // After every queued switch of a step <= this one (plan order first at equal steps).
  auto it = std::upper_bound(queue_.begin(), queue_.end(), step,
                             [](std::uint64_t s, const PlannedSwitch& q) { return s < q.step; });
  queue_.insert(it, std::move(sw));
  return step;
}

::uvms::Mode Planner::finalMode() const { return queue_.empty() ? mode_ : queue_.back().mode; }

double Planner::weight(std::uint64_t k) const {
  return static_cast<long>(k) >= cur_.start_step ? cur_.at(static_cast<long>(k))
                                                 : prev_.at(static_cast<long>(k));
}

void Planner::fill(std::uint32_t vehicle_id, std::uint64_t j, double dt,
                   ::uvms::SupervisorStatus& s) const {
  s.vehicle_id(vehicle_id);
  s.mode(mode_);
  s.previous_mode(prev_mode_);
  s.switch_step(static_cast<std::uint64_t>(cur_.start_step));
  s.blend_steps(static_cast<std::uint32_t>(cur_.steps));
  s.step(j);
  s.t(static_cast<double>(j) * dt);
  s.switch_count(count_);
  s.reason(reason_.substr(0, 127).c_str());
  s.valid_through_step(promised_);
  s.blend_from(cur_.from);
  s.blend_to(cur_.to);
  s.prev_switch_step(static_cast<std::uint64_t>(prev_.start_step));
  s.prev_blend_steps(static_cast<std::uint32_t>(prev_.steps));
  s.prev_blend_from(prev_.from);
  s.prev_blend_to(prev_.to);
  s.weight(weight(j));
}

std::vector<PlannedSwitch> parseModePlan(const std::string& text, double dt) {
  std::vector<PlannedSwitch> out;
  std::stringstream ss(text);
  std::string item;
  double previous = 0.0;
  while (std::getline(ss, item, ',')) {
    const auto colon = item.find(':');
    if (colon == std::string::npos)
      throw std::invalid_argument("--mode-plan: '" + item + "' is not TIME:MODE (e.g. 0:mpc,10:rmpf)");
    double t = 0.0;
    try {
      std::size_t used = 0;
      t = std::stod(item.substr(0, colon), &used);
      if (used != colon) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw std::invalid_argument("--mode-plan: time '" + item.substr(0, colon) +
                                  "' is not a number of seconds");
    }
    if (!(std::isfinite(t) && t >= previous))
      throw std::invalid_argument("--mode-plan: times must be finite, >= 0 and non-decreasing (got " +
                                  item.substr(0, colon) + ")");
    previous = t;
    ::uvms::Mode mode;
    if (!conversions::modeFromString(item.substr(colon + 1), mode))
      throw std::invalid_argument("--mode-plan: mode '" + item.substr(colon + 1) +
                                  "' is not allowed (mpc, rmpf, hold)");
    PlannedSwitch sw;
    sw.step = static_cast<std::uint64_t>(sim::stepOfTime(t, dt));
    sw.mode = mode;
    sw.reason = "plan t=" + item.substr(0, colon);
    out.push_back(sw);
  }
  if (out.empty()) throw std::invalid_argument("--mode-plan: empty (e.g. 0:mpc,10:rmpf)");
  return out;
}

}  // namespace uvms::supervisor
