#include "fuzzy_service.hpp"

#include <spdlog/spdlog.h>

#include <uvms/dds/conversions.hpp>

namespace uvms::fuzzysvc {

using namespace std::chrono_literals;

void FuzzyService::configure(svc::Context& ctx) {
  try {
    comp_ = std::make_unique<rmpf::Compensator>(ctx.scenario.controller);
  } catch (const std::exception& e) {
    throw svc::UsageError(std::string("--scenario: controller: ") + e.what());
  }
}

void FuzzyService::open(svc::Context& ctx) {
  auto& p = *ctx.participant;
  state_ = std::make_unique<dds::Reader<::uvms::PlantState>>(p, dds::kPlantStateTopic,
                                                             dds::ReaderOptions{dds::kLockstepFifo, ctx.waker});
  ref_ = std::make_unique<dds::Reader<::uvms::Reference>>(p, dds::kReferenceTopic,
                                                          dds::ReaderOptions{dds::kLockstepFifo, ctx.waker});
  status_ = std::make_unique<dds::Reader<::uvms::SupervisorStatus>>(
      p, dds::kSupervisorStatusTopic, dds::ReaderOptions{16, ctx.waker});
  out_ = std::make_unique<dds::Writer<::uvms::Compensation>>(p, dds::kCompensationTopic);
}

void FuzzyService::drain(svc::Context& ctx) {
  const std::uint32_t me = ctx.options.vehicle_id;
  const bool lockstep = ctx.clock == svc::Clock::kLockstep;
  ::uvms::PlantState s;
  // Lockstep: stop taking states once the ring would overflow (they wait in DDS).
  while (takesStates(lockstep) && state_->pop(s)) {
    if (s.vehicle_id() != me) continue;
    if (states_in_++ == 0) first_state_ = static_cast<std::int64_t>(s.step());
    if (!have_newest_state_ || s.step() >= newest_state_.step()) {
      if (have_newest_state_ && s.step() > newest_state_.step() && !lockstep &&
          newest_state_.step() >= next_)
        ++skipped_states_;
      newest_state_ = s;
      have_newest_state_ = true;
      state_seen_ = svc::SteadyClock::now();
    }
    if (!states_.put(s.step(), s, next_)) ++ring_overflow_;
  }
  ::uvms::Reference r;
  while (takesRefs(lockstep) && ref_->pop(r)) {
    if (r.vehicle_id() != me) continue;
    if (!dds::all_finite(r)) {  // never stored: it would replace the real sample of its step
      ++rejected_refs_;
      continue;
    }
    if (refs_in_++ == 0) first_ref_ = static_cast<std::int64_t>(r.step());
    if (!refs_.put(r.step(), r, next_)) ++ring_overflow_;
    if (!have_newest_ref_ || r.step() >= newest_ref_.step()) {
      newest_ref_ = r;
      have_newest_ref_ = true;
    }
  }
  ::uvms::SupervisorStatus st;
  while (status_->pop(st))
    if (st.vehicle_id() == me) tracker_.absorb(st);
}

void FuzzyService::computeAndPublish(svc::Context& ctx, const ::uvms::PlantState& s,
                                     const ::uvms::Reference& ref, double w, ::uvms::Mode mode,
                                     std::uint64_t hold_start) {
  const auto t0 = svc::SteadyClock::now();
  plant::State x;
  dds::from_idl(s, x);
  control::Reference r;
  dds::from_idl(ref, r);
  const control::Reference& used = hold_.apply(mode, hold_start, r, held_ref_);
  control::Actuation previous;  // what the plant did with the last command
  dds::from_idl(s, previous);
  rmpf::Compensation c;
  comp_->step(x, used, previous, w, ctx.scenario.dt, c);
  const auto t1 = svc::SteadyClock::now();
  dds::to_idl(c, w, dds::Stamp{ctx.options.vehicle_id, s.step(), s.t()}, sample_);
  if (!out_->write(sample_)) ++write_failures_;
  const auto t2 = svc::SteadyClock::now();
  compute_.add(svc::microsBetween(t0, t1));
  latency_.add(svc::microsBetween(state_seen_, t2));
  if (steps_ > 0) period_.add(svc::microsBetween(last_out_, t2));
  last_out_ = t2;
  ++steps_;
}

bool FuzzyService::plantLeftAfterLastStep(std::uint64_t n) {
  if (!plant_gone_.check(next_ >= n, [&] { return state_->matched(); })) return false;
  dds::log_plant_gone(n - 1, plant_gone_);
  final_state_missing_ = done_ = true;
  return true;
}

int FuzzyService::run(svc::Context& ctx) {
  const auto n = static_cast<std::uint64_t>(ctx.scenario.steps());
  const bool lockstep = ctx.clock == svc::Clock::kLockstep;
  while (!ctx.stopRequested()) {
    drain(ctx);
    bool progressed = false;
    if (lockstep) {
      if (next_ >= n && have_newest_state_ && newest_state_.step() >= n) {
        spdlog::info("final state {} seen: done after {} compensations", newest_state_.step(), steps_);
        done_ = true;
        return svc::kExitOk;
      }
      const ::uvms::PlantState* s = states_.get(next_);
      const ::uvms::Reference* r = refs_.get(next_);
      if (next_ < n && s != nullptr && r != nullptr && tracker_.validThrough(next_)) {
        computeAndPublish(ctx, *s, *r, tracker_.weight(next_), tracker_.mode(next_),
                          tracker_.modeStart(next_));
        tracker_.prune(next_);
        ++next_;
        progressed = true;
        stuck_.progressed();
      } else if (next_ < n) {
        // This step cannot be done yet: say which input it lacks, every 5 s, as the plant
        // does for its own (before the plant starts too: then it is the PlantState).
        if (stuck_.due(svc::SteadyClock::now())) {
          spdlog::warn("step {}: still waiting for{}{}{} (received {} states from step {}, {} "
                       "references from step {}; newest state {}, reference {}; writers matched: "
                       "state {}, reference {}, status {})",
                       next_, s == nullptr ? " PlantState" : "", r == nullptr ? " Reference" : "",
                       tracker_.validThrough(next_) ? "" : " SupervisorStatus", states_in_,
                       first_state_, refs_in_, first_ref_,
                       have_newest_state_ ? static_cast<std::int64_t>(newest_state_.step()) : -1,
                       have_newest_ref_ ? static_cast<std::int64_t>(newest_ref_.step()) : -1,
                       state_->matched(), ref_->matched(), status_->matched());
        }
      }
    } else {
      if (have_newest_state_ && newest_state_.step() >= n) {
        spdlog::info("final state {} seen: done after {} compensations", newest_state_.step(), steps_);
        done_ = true;
        return svc::kExitOk;
      }
      if (have_newest_state_ && newest_state_.step() >= next_ && tracker_.any()) {
        const ::uvms::PlantState s = newest_state_;
        const std::uint64_t k = s.step();
        const ::uvms::Reference* r = refs_.get(k);
        if (r == nullptr && have_newest_ref_) {
          r = &newest_ref_;
          ++stale_refs_;
        }
        if (r != nullptr) {
          const ::uvms::Reference ref = *r;
          computeAndPublish(ctx, s, ref, tracker_.weight(k), tracker_.mode(k), tracker_.modeStart(k));
          tracker_.prune(k);
          next_ = k + 1;
          progressed = true;
        }
      }
    }
    if (progressed) continue;
    if (plantLeftAfterLastStep(n)) return svc::kExitOk;
    ++waits_;
    // Only queues drain() will take from: a sample held back by the flow control must not
    // end the wait, or a service stuck on a missing step spins a core (a secured run did:
    // 765 million waits in 150 s, docs/security.md).
    // Lockstep: wake only when every input step next_ lacks has something queued (the
    // reference of step k + 8 or a status arriving while the state of k is missing does not
    // wake this thread; a sample of another step costs one re-check). notify() evaluates
    // this too (dds::Waker), with this loop blocked here.
    const bool takes_states = takesStates(lockstep);
    const bool takes_refs = takesRefs(lockstep);
    ctx.waker->wait_for(100ms, [&] {
      const bool states = takes_states && state_->queued() > 0;
      const bool refs = takes_refs && ref_->queued() > 0;
      const bool statuses = status_->queued() > 0;
      if (!lockstep) return states || refs || statuses;
      if (next_ >= n) return states;  // only the final state is still to come
      return (states || states_.get(next_) != nullptr) && (refs || refs_.get(next_) != nullptr) &&
             (statuses || tracker_.validThrough(next_));
    });
  }
  return svc::kExitOk;
}

void FuzzyService::finish(svc::Context& ctx) {
  svc::writeJsonFile(ctx.outPath("fuzzy.stats.json"),
                     nlohmann::json{{"service", "fuzzy"},
                                    {"run_id", ctx.options.run_id},
                                    {"clock", svc::clockName(ctx.clock)},
                                    {"completed", done_},
                                    {"final_state_missing", final_state_missing_},
                                    {"steps", steps_},
                                    {"next_step", next_},
                                    {"waits", waits_},
                                    {"received", {{"states", states_in_},
                                                  {"first_state_step", first_state_},
                                                  {"references", refs_in_},
                                                  {"first_reference_step", first_ref_}}},
                                    {"skipped_states", skipped_states_},
                                    {"stale_references", stale_refs_},
                                    {"ring_overflows", ring_overflow_},
                                    {"rejected_references", rejected_refs_},
                                    {"missed_status_ramps", tracker_.missedRamps()},
                                    {"statuses", tracker_.absorbed()},
                                    {"write_failures", write_failures_ + out_->failures()},
                                    {"write_retries", out_->retries()},
                                    {"compute_us", compute_.json()},
                                    {"latency_us", latency_.json()},
                                    {"period_us", period_.json()}});
}

}  // namespace uvms::fuzzysvc
