#include <uvms/sim/mode_schedule.hpp>

#include <cmath>
#include <stdexcept>

namespace uvms::sim {

long stepOfTime(double time, double dt) {
  const double k = time / dt;
  // 2^63 is exact in double; lround of anything at or past it is undefined.
  constexpr double kLimit = 9223372036854775808.0;
  if (!(k < kLimit)) return kNeverStep;  // also NaN
  if (!(k > -kLimit)) return std::numeric_limits<long>::min();
  return std::lround(k);
}

long blendSteps(double blend_time, double dt) { return stepOfTime(blend_time, dt); }

std::vector<long> planSwitchSteps(const ModePlan& plan, double dt) {
  std::vector<long> steps;
  steps.reserve(plan.switches.size());
  double previous = 0.0;
  for (const auto& sw : plan.switches) {
    if (!(std::isfinite(sw.time) && sw.time >= previous))
      throw std::invalid_argument("mode_plan: times must be finite, >= 0 and non-decreasing");
    previous = sw.time;
    steps.push_back(stepOfTime(sw.time, dt));
  }
  return steps;
}

rmpf::BlendRamp rampAfterSwitch(const rmpf::BlendRamp& current, long step, double target,
                                long blend_steps) {
  if (step == 0) return rmpf::BlendRamp{target, target, 0, 0};
  return rmpf::BlendRamp{current.at(step), target, step, blend_steps};
}

bool RampHistory::add(long start, const rmpf::BlendRamp& ramp, int tag) {
  if (size_ > 0) {
    Entry& newest = entries_[size_ - 1];
    if (start < newest.start) return false;
    if (start == newest.start) {
      newest.ramp = ramp;
      newest.tag = tag;
      return true;
    }
  }
  if (size_ == kCapacity) {  // drop the oldest: a consumer this far behind is already lost
    for (std::size_t i = 1; i < size_; ++i) entries_[i - 1] = entries_[i];
    --size_;
  }
  entries_[size_++] = Entry{start, ramp, tag};
  return true;
}

const RampHistory::Entry* RampHistory::find(long k) const {
  for (std::size_t i = size_; i > 0; --i)
    if (entries_[i - 1].start <= k) return &entries_[i - 1];
  return nullptr;
}

double RampHistory::weight(long k) const {
  if (const Entry* e = find(k)) return e->ramp.at(k);
  return size_ > 0 ? entries_[0].ramp.from : 0.0;
}

int RampHistory::tag(long k) const {
  const Entry* e = find(k);
  return e != nullptr ? e->tag : 0;
}

long RampHistory::start(long k) const {
  const Entry* e = find(k);
  return e != nullptr ? e->start : 0;
}

void RampHistory::prune(long k) {
  std::size_t keep_from = 0;
  for (std::size_t i = 0; i < size_; ++i)
    if (entries_[i].start <= k) keep_from = i;
  if (keep_from == 0) return;
  for (std::size_t i = keep_from; i < size_; ++i) entries_[i - keep_from] = entries_[i];
  size_ -= keep_from;
}

long RampHistory::newestStart() const { return size_ > 0 ? entries_[size_ - 1].start : -1; }

}  // namespace uvms::sim
