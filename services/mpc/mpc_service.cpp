#include "mpc_service.hpp"

#include <cmath>

#include <spdlog/spdlog.h>

#include <uvms/dds/conversions.hpp>

namespace uvms::mpcsvc {

using namespace std::chrono_literals;

void MpcService::configure(svc::Context& ctx) {
  if (!(std::isfinite(opts_.comp_wait_us) && opts_.comp_wait_us >= 0.0 && opts_.comp_wait_us <= 1e6))
    throw svc::UsageError("--comp-wait-us: must be in [0, 1e6] (got " +
                          std::to_string(opts_.comp_wait_us) + ")");
  if (!(std::isfinite(opts_.comp_max_age_ms) && opts_.comp_max_age_ms >= 0.0 &&
        opts_.comp_max_age_ms <= 1e4))
    throw svc::UsageError("--comp-max-age-ms: must be in [0, 1e4] (got " +
                          std::to_string(opts_.comp_max_age_ms) + ")");
  // In whole steps, rounded down: "at most this old" never lets an older one through.
  comp_max_age_steps_ =
      static_cast<std::uint64_t>(std::floor(opts_.comp_max_age_ms * 1e-3 / ctx.scenario.dt + 1e-9));
  try {
    law_ = std::make_unique<mpc::MpcLaw>(ctx.scenario.controller.nominal,
                                         ctx.scenario.controller.prediction_time);
  } catch (const std::exception& e) {
    throw svc::UsageError(std::string("--scenario: controller: ") + e.what());
  }
}

void MpcService::open(svc::Context& ctx) {
  auto& p = *ctx.participant;
  state_ = std::make_unique<dds::Reader<::uvms::PlantState>>(p, dds::kPlantStateTopic,
                                                             dds::ReaderOptions{dds::kLockstepFifo, ctx.waker});
  ref_ = std::make_unique<dds::Reader<::uvms::Reference>>(p, dds::kReferenceTopic,
                                                          dds::ReaderOptions{dds::kLockstepFifo, ctx.waker});
  comp_ = std::make_unique<dds::Reader<::uvms::Compensation>>(p, dds::kCompensationTopic,
                                                              dds::ReaderOptions{dds::kLockstepFifo, ctx.waker});
  status_ = std::make_unique<dds::Reader<::uvms::SupervisorStatus>>(
      p, dds::kSupervisorStatusTopic, dds::ReaderOptions{16, ctx.waker});
  cmd_ = std::make_unique<dds::Writer<::uvms::ActuatorCommand>>(p, dds::kActuatorCommandTopic);
}

void MpcService::drain(svc::Context& ctx) {
  const std::uint32_t me = ctx.options.vehicle_id;
  ::uvms::PlantState s;
  while (state_->pop(s)) {
    if (s.vehicle_id() != me) continue;
    if (!have_newest_state_ || s.step() >= newest_state_.step()) {
      if (have_newest_state_ && s.step() > newest_state_.step() &&
          ctx.clock == svc::Clock::kRealtime && newest_state_.step() >= next_)
        ++skipped_states_;
      newest_state_ = s;
      have_newest_state_ = true;
      state_seen_ = svc::SteadyClock::now();
    }
    if (!states_.put(s.step(), s, next_)) ++ring_overflow_;
  }
  ::uvms::Reference r;
  while (ref_->pop(r)) {
    if (r.vehicle_id() != me) continue;
    if (!dds::all_finite(r)) {  // never stored: it would replace the real sample of its step
      ++rejected_refs_;
      continue;
    }
    if (!refs_.put(r.step(), r, next_)) ++ring_overflow_;
    if (!have_newest_ref_ || r.step() >= newest_ref_.step()) {
      newest_ref_ = r;
      have_newest_ref_ = true;
    }
  }
  ::uvms::Compensation c;
  while (comp_->pop(c)) {
    if (c.vehicle_id() != me) continue;
    if (!dds::all_finite(c)) {  // never stored: it would replace the real sample of its step
      ++rejected_comps_;
      continue;
    }
    if (!comps_.put(c.step(), c, next_)) ++ring_overflow_;
    if (!have_newest_comp_ || c.step() >= newest_comp_.step()) {
      newest_comp_ = c;
      have_newest_comp_ = true;
    }
  }
  ::uvms::SupervisorStatus st;
  while (status_->pop(st))
    if (st.vehicle_id() == me) tracker_.absorb(st);
}

void MpcService::computeAndPublish(svc::Context& ctx, const ::uvms::PlantState& s,
                                   const ::uvms::Reference& ref, const rmpf::Compensation& comp,
                                   double w, ::uvms::Mode mode, std::uint64_t hold_start) {
  const auto t0 = svc::SteadyClock::now();
  plant::State x;
  dds::from_idl(s, x);
  control::Reference r;
  dds::from_idl(ref, r);
  const control::Reference& used = hold_.apply(mode, hold_start, r, held_ref_);
  rmpf::ControlOutput out;
  law_->compute(x, used, out.tau_mpc, ws_);
  // w == 0: comp is zero, so combine gives tau_mpc exactly (as in-process).
  out.tau = rmpf::combine(out.tau_mpc, comp, w);
  out.weight = w;
  out.compensation = comp;
  const auto t1 = svc::SteadyClock::now();
  dds::to_idl(out, mode, "mpc", dds::Stamp{ctx.options.vehicle_id, s.step(), s.t()}, cmd_sample_);
  if (!cmd_->write(cmd_sample_)) ++write_failures_;
  const auto t2 = svc::SteadyClock::now();
  compute_.add(svc::microsBetween(t0, t1));
  latency_.add(svc::microsBetween(state_seen_, t2));
  if (steps_ > 0) period_.add(svc::microsBetween(last_cmd_, t2));
  last_cmd_ = t2;
  ++steps_;
}

bool MpcService::plantLeftAfterLastStep(std::uint64_t n) {
  if (!plant_gone_.check(next_ >= n, [&] { return state_->matched(); })) return false;
  dds::log_plant_gone(n - 1, plant_gone_);
  final_state_missing_ = done_ = true;
  return true;
}

int MpcService::runLockstep(svc::Context& ctx) {
  const auto n = static_cast<std::uint64_t>(ctx.scenario.steps());
  const rmpf::Compensation zero;
  rmpf::Compensation comp;
  bool waiting_comp = false;
  while (!ctx.stopRequested()) {
    drain(ctx);
    if (have_newest_state_ && newest_state_.step() >= n) {
      spdlog::info("final state {} seen: done after {} commands", newest_state_.step(), steps_);
      done_ = true;
      return svc::kExitOk;
    }
    if (plantLeftAfterLastStep(n)) return svc::kExitOk;
    const ::uvms::PlantState* s = states_.get(next_);
    const ::uvms::Reference* r = refs_.get(next_);
    bool progressed = false;
    if (s != nullptr && r != nullptr && tracker_.validThrough(next_)) {
      const double w = tracker_.weight(next_);
      const ::uvms::Mode mode = tracker_.mode(next_);
      const ::uvms::Compensation* c = w != 0.0 ? comps_.get(next_) : nullptr;
      if (w == 0.0 || c != nullptr) {
        if (c != nullptr) dds::from_idl(*c, comp);
        if (waiting_comp) ++comp_waits_;
        waiting_comp = false;
        computeAndPublish(ctx, *s, *r, w != 0.0 ? comp : zero, w, mode, tracker_.modeStart(next_));
        tracker_.prune(next_);
        ++next_;
        progressed = true;
        stuck_.progressed();
      } else {
        waiting_comp = true;
      }
    }
    if (progressed) continue;
    if (next_ < n && stuck_.due(svc::SteadyClock::now())) {
      // Which input this step lacks, every 5 s (a lost stream shows as one missing input).
      const auto newest = [](bool have, std::uint64_t step) {
        return have ? static_cast<std::int64_t>(step) : std::int64_t{-1};
      };
      const bool have_status = tracker_.validThrough(next_);
      spdlog::warn("step {}: still waiting for{}{}{}{} (newest state {}, reference {}, "
                   "compensation {}; writers matched: state {}, reference {}, compensation {}, "
                   "status {})",
                   next_, s == nullptr ? " PlantState" : "", r == nullptr ? " Reference" : "",
                   have_status ? "" : " SupervisorStatus",
                   waiting_comp ? " Compensation" : "",
                   newest(have_newest_state_, newest_state_.step()),
                   newest(have_newest_ref_, newest_ref_.step()),
                   newest(have_newest_comp_, newest_comp_.step()), state_->matched(),
                   ref_->matched(), comp_->matched(), status_->matched());
    }
    ++waits_;
    // Wake only when every input step next_ lacks has something queued: the state of k
    // arriving before fuzzy's compensation of k, or a reference of k + 8, does not wake this
    // thread (a sample of another step costs one re-check). notify() evaluates this too
    // (dds::Waker), with this loop blocked here.
    ctx.waker->wait_for(100ms, [&] {
      const bool states = state_->queued() > 0;
      if (next_ >= n) return states;  // only the final state is still to come
      if (!states && states_.get(next_) == nullptr) return false;
      if (ref_->queued() == 0 && refs_.get(next_) == nullptr) return false;
      if (!tracker_.validThrough(next_)) return status_->queued() > 0;
      return tracker_.weight(next_) == 0.0 || comp_->queued() > 0 || comps_.get(next_) != nullptr;
    });
  }
  return svc::kExitOk;
}

int MpcService::runRealtime(svc::Context& ctx) {
  const auto n = static_cast<std::uint64_t>(ctx.scenario.steps());
  const auto comp_wait = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double, std::micro>(opts_.comp_wait_us));
  const rmpf::Compensation zero;
  rmpf::Compensation comp;
  while (!ctx.stopRequested()) {
    drain(ctx);
    if (have_newest_state_ && newest_state_.step() >= n) {
      spdlog::info("final state {} seen: done after {} commands", newest_state_.step(), steps_);
      done_ = true;
      return svc::kExitOk;
    }
    if (plantLeftAfterLastStep(n)) return svc::kExitOk;
    if (have_newest_state_ && newest_state_.step() >= next_ && tracker_.any()) {
      const ::uvms::PlantState s = newest_state_;
      const std::uint64_t k = s.step();
      const ::uvms::Reference* r = refs_.get(k);
      if (r == nullptr && have_newest_ref_) r = &newest_ref_;
      if (r != nullptr) {
        const double w = tracker_.weight(k);
        const ::uvms::Mode mode = tracker_.mode(k);
        const ::uvms::Compensation* c = nullptr;
        if (w != 0.0) {
          c = comps_.get(k);
          if (c == nullptr) {
            const auto until = svc::SteadyClock::now() + comp_wait;
            while (c == nullptr && svc::SteadyClock::now() < until && !ctx.stopRequested()) {
              ctx.waker->wait_for(until - svc::SteadyClock::now(),
                                  [&] { return comp_->queued() > 0; });
              drain(ctx);
              c = comps_.get(k);
            }
          }
          if (c == nullptr && have_newest_comp_) {
            const std::uint64_t age = k > newest_comp_.step() ? k - newest_comp_.step() : 0;
            if (age <= comp_max_age_steps_) {
              c = &newest_comp_;
              ++stale_comp_;
            } else {
              ++expired_comp_;
              if (!comp_expired_) {
                comp_expired_ = true;
                ++expiry_episodes_;
                spdlog::warn("step {}: newest compensation is for step {} ({} steps > {} ms old): "
                             "plain MPC (w = 0) until the compensator returns",
                             k, newest_comp_.step(), age, opts_.comp_max_age_ms);
              }
            }
          } else if (c == nullptr) {
            ++no_comp_;
          }
          if (c != nullptr && comp_expired_) {
            comp_expired_ = false;
            spdlog::info("step {}: compensation back (step {}): w = {} again", k, c->step(), w);
          }
        }
        if (c != nullptr) dds::from_idl(*c, comp);
        const ::uvms::Reference ref = *r;
        computeAndPublish(ctx, s, ref, c != nullptr ? comp : zero, c != nullptr ? w : 0.0, mode,
                          tracker_.modeStart(k));
        tracker_.prune(k);
        next_ = k + 1;
        continue;
      }
    }
    ++waits_;
    ctx.waker->wait_for(100ms, [&] { return state_->queued() > 0; });
  }
  return svc::kExitOk;
}

int MpcService::run(svc::Context& ctx) {
  return ctx.clock == svc::Clock::kLockstep ? runLockstep(ctx) : runRealtime(ctx);
}

void MpcService::finish(svc::Context& ctx) {
  svc::writeJsonFile(
      ctx.outPath("mpc.stats.json"),
      nlohmann::json{{"service", "mpc"},
                     {"run_id", ctx.options.run_id},
                     {"clock", svc::clockName(ctx.clock)},
                     {"completed", done_},
                     {"final_state_missing", final_state_missing_},
                     {"steps", steps_},
                     {"next_step", next_},
                     {"waits", waits_},
                     {"compensation_waits", comp_waits_},
                     {"stale_compensations", stale_comp_},
                     {"missing_compensations", no_comp_},
                     {"expired_compensations", expired_comp_},
                     {"compensation_expiry_episodes", expiry_episodes_},
                     {"compensation_max_age_ms", opts_.comp_max_age_ms},
                     {"rejected_compensations", rejected_comps_},
                     {"skipped_states", skipped_states_},
                     {"ring_overflows", ring_overflow_},
                     {"rejected_references", rejected_refs_},
                     {"missed_status_ramps", tracker_.missedRamps()},
                     {"statuses", tracker_.absorbed()},
                     {"write_failures", write_failures_ + cmd_->failures()},
                     {"write_retries", cmd_->retries()},
                     {"compute_us", compute_.json()},
                     {"latency_us", latency_.json()},
                     {"period_us", period_.json()}});
}

}  // namespace uvms::mpcsvc
