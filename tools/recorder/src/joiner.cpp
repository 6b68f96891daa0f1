#include <uvms/recording/joiner.hpp>

#include <uvms/conversions/conversions.hpp>

namespace uvms::recording {

using conversions::toVec4;

sim::Mode toSimMode(::uvms::Mode mode) {
  return mode == ::uvms::MODE_RMPF ? sim::Mode::kRmpf : sim::Mode::kMpc;
}

StepJoiner::StepJoiner(const JoinOptions& options, sim::SampleSink& sink)
    : options_(options), sink_(sink), slots_(static_cast<std::size_t>(options.window < 2 ? 2 : options.window)) {
  options_.window = static_cast<long>(slots_.size());
}

bool StepJoiner::accepts(std::uint64_t step) const {
  const long k = static_cast<long>(step);
  if (options_.final_step > 0 && k >= options_.final_step) return true;  // final state or beyond
  return k < next_ + options_.window;
}

bool StepJoiner::joinLate(std::uint64_t step) {
  if (taken_ || options_.clock != Clock::kRealtime) return false;
  const long k = static_cast<long>(step);
  if (options_.final_step > 0 && k >= options_.final_step) return false;
  if (k < next_ + options_.realtime_lag) return false;
  next_ = k;
  counters_.joined_at = k;
  joined_late_ = true;
  return true;
}

StepJoiner::Slot* StepJoiner::open(std::uint64_t step, unsigned part) {
  taken_ = true;
  const long k = static_cast<long>(step);
  if (k < next_) {
    ++counters_.stale;
    return nullptr;
  }
  Slot& slot = slots_[static_cast<std::size_t>(k % options_.window)];
  if (slot.step != k) {
    slot.step = k;
    slot.have = 0;
    slot.sample = sim::Sample();
    slot.sample.step = k;
  }
  if ((slot.have & part) != 0) {
    ++counters_.duplicates;
    return nullptr;
  }
  slot.have |= part;
  return &slot;
}

bool StepJoiner::add(const ::uvms::PlantState& s) {
  const long k = static_cast<long>(s.step());
  if (options_.final_step > 0 && k >= options_.final_step) {
    // State N is the state after the last step: it ends the run but has no row; it carries
    // the last row's applied torque.
    final_seen_ = true;
    if (k > newest_state_) newest_state_ = k;
    if (k == options_.final_step) addApplied(s);
    drain();
    return true;
  }
  if (!accepts(s.step())) return false;
  if (k > newest_state_) newest_state_ = k;
  if (Slot* slot = open(s.step(), kState)) {
    slot->sample.t = s.t();
    slot->sample.q = toVec4(s.q());
    slot->sample.qd = toVec4(s.qd());
  }
  addApplied(s);
  drain();
  return true;
}

void StepJoiner::addApplied(const ::uvms::PlantState& s) {
  // What acted over step k - 1 comes with state k.
  if (s.step() == 0 || static_cast<long>(s.step()) - 1 < next_) return;
  if (Slot* slot = open(s.step() - 1, kApplied)) {
    slot->sample.tau_applied = toVec4(s.tau_applied());
    slot->sample.held = s.held();
  }
}

bool StepJoiner::add(const ::uvms::Reference& s) {
  if (!accepts(s.step())) return false;
  if (options_.final_step > 0 && static_cast<long>(s.step()) >= options_.final_step) return true;
  if (Slot* slot = open(s.step(), kRef)) {
    slot->sample.q_d = toVec4(s.q());
    slot->sample.qd_d = toVec4(s.qd());
    if ((slot->have & kState) == 0) slot->sample.t = s.t();
  }
  drain();
  return true;
}

bool StepJoiner::add(const ::uvms::ActuatorCommand& s) {
  if (!accepts(s.step())) return false;
  if (options_.final_step > 0 && static_cast<long>(s.step()) >= options_.final_step) return true;
  if (Slot* slot = open(s.step(), kCmd)) {
    slot->sample.tau = toVec4(s.tau());
    slot->sample.tau_mpc = toVec4(s.tau_mpc());
    slot->sample.weight = s.weight();
    slot->sample.mode = toSimMode(s.mode());
  }
  drain();
  return true;
}

bool StepJoiner::add(const ::uvms::Compensation& s) {
  if (!accepts(s.step())) return false;
  if (options_.final_step > 0 && static_cast<long>(s.step()) >= options_.final_step) return true;
  if (Slot* slot = open(s.step(), kComp)) {
    slot->sample.delta_est = toVec4(s.delta_est());
    slot->sample.rho = toVec4(s.rho());
    slot->sample.u_fuzzy = toVec4(s.u_fuzzy());
  }
  drain();
  return true;
}

bool StepJoiner::add(const ::uvms::DisturbanceApplied& s) {
  if (!accepts(s.step())) return false;
  if (options_.final_step > 0 && static_cast<long>(s.step()) >= options_.final_step) return true;
  if (Slot* slot = open(s.step(), kDist)) slot->sample.disturbance = toVec4(s.force());
  drain();
  return true;
}

bool StepJoiner::firstRowComplete(const Slot& slot) const {
  const unsigned needed = kState | kRef | kCmd | kDist;
  if ((slot.have & needed) != needed) return false;
  return slot.sample.weight == 0.0 || (slot.have & kComp) != 0;
}

bool StepJoiner::complete(const Slot& slot) const {
  if (slot.step != next_) return false;
  if (slot.have == kAll) return true;
  if (options_.clock == Clock::kRealtime && joined_late_ && counters_.rows == 0 && !firstRowComplete(slot))
    return false;
  if (options_.clock == Clock::kLockstep) {
    // Everything but the compensation, in a step the MPC did not need it (weight 0):
    // the compensator may lag; wait for it a bounded number of steps.
    const unsigned rest = kState | kRef | kCmd | kDist | kApplied;
    return (slot.have & rest) == rest && slot.sample.weight == 0.0 &&
           newest_state_ >= next_ + options_.compensation_lag;
  }
  return (slot.have & kState) != 0 && newest_state_ >= next_ + options_.realtime_lag;
}

void StepJoiner::emit(Slot& slot) {
  sim::Sample& s = slot.sample;
  if (slot.have != kAll) {
    ++counters_.incomplete_rows;
    if ((slot.have & kComp) == 0) ++counters_.missing_compensation;
    if (options_.clock == Clock::kRealtime) {
      if ((slot.have & kRef) == 0) {
        s.q_d = held_.q_d;
        s.qd_d = held_.qd_d;
      }
      if ((slot.have & kCmd) == 0) {
        s.tau = held_.tau;
        s.tau_mpc = held_.tau_mpc;
        s.weight = held_.weight;
        s.mode = held_.mode;
      }
      if ((slot.have & kComp) == 0) {
        s.delta_est = held_.delta_est;
        s.rho = held_.rho;
        s.u_fuzzy = held_.u_fuzzy;
      }
      if ((slot.have & kDist) == 0) s.disturbance = held_.disturbance;
      if ((slot.have & kApplied) == 0) {
        s.tau_applied = held_.tau_applied;
        s.held = held_.held;
      }
    }
  }
  sink_.consume(s);
  held_ = s;
  ++counters_.rows;
  slot.step = -1;
  slot.have = 0;
  ++next_;
}

void StepJoiner::drain() {
  for (;;) {
    if (options_.final_step > 0 && next_ >= options_.final_step) return;
    Slot& slot = slots_[static_cast<std::size_t>(next_ % options_.window)];
    if (slot.step == next_ && complete(slot)) {
      emit(slot);
      continue;
    }
    // Realtime: a step whose state never came is skipped once later states arrived.
    if (options_.clock == Clock::kRealtime && slot.step != next_ &&
        newest_state_ >= next_ + options_.realtime_lag) {
      ++counters_.skipped_rows;
      ++next_;
      continue;
    }
    // A late join has no previous row to hold from: its first row is one with every part its
    // mode needs (a held default would claim mode mpc, weight 0 and zero references).
    if (options_.clock == Clock::kRealtime && slot.step == next_ && joined_late_ && counters_.rows == 0 &&
        !firstRowComplete(slot) && newest_state_ >= next_ + options_.realtime_lag) {
      ++counters_.skipped_rows;
      slot.step = -1;
      slot.have = 0;
      ++next_;
      continue;
    }
    if (options_.clock == Clock::kRealtime && slot.step == next_ && (slot.have & kState) == 0 &&
        newest_state_ >= next_ + options_.realtime_lag) {
      ++counters_.skipped_rows;
      slot.step = -1;
      slot.have = 0;
      ++next_;
      continue;
    }
    return;
  }
}

void StepJoiner::finish() {
  const long end = options_.final_step > 0 ? options_.final_step : newest_state_ + 1;
  while (next_ < end && next_ <= newest_state_) {
    Slot& slot = slots_[static_cast<std::size_t>(next_ % options_.window)];
    if (slot.step == next_ && (slot.have & kState) != 0 &&
        !(joined_late_ && counters_.rows == 0 && !firstRowComplete(slot))) {
      emit(slot);
    } else {
      ++counters_.skipped_rows;
      if (slot.step == next_) {
        slot.step = -1;
        slot.have = 0;
      }
      ++next_;
    }
  }
}

bool StepJoiner::done() const {
  return options_.final_step > 0 && final_seen_ && next_ >= options_.final_step;
}

}  // namespace uvms::recording
