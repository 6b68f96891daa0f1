#pragma once
/// @file A vehicle whose samples are pure functions of the step (the reference, the
/// disturbance injector): it publishes Sample(k) for every k <= j + ahead, j being the
/// newest step of the plant's progress stream (0..ahead at the start), `batch` samples at a
/// time so a consumer takes them in one wake-up. `ahead` is aheadSteps() (progress.hpp):
/// lockstep the lookahead, real time 8 ms at the loop rate, never less than one progress
/// period; in real time never for a state already past. Ends on the final state N.
#include <algorithm>
#include <cstdint>

#include <spdlog/spdlog.h>

#include <uvms/runtime/process.hpp>
#include <uvms/runtime/progress.hpp>
#include <uvms/runtime/time.hpp>

namespace uvms::runtime {

class AheadVehicle : public Vehicle {
 public:
  /// output: the writer whose readers must see steps 0.. (a late-matched one gets them again).
  /// state_rules: the rule set of the plant states it follows.
  template <class T>
  AheadVehicle(Process& p, std::size_t index, std::uint64_t lookahead, Writer<T>& output,
               Rules<::uvms::PlantState> state_rules = nullptr)
      : Vehicle(p, index),
        state_("PlantState"),
        output_topic_(output.spec().name),
        output_matched_([&output] { return output.matched(); }),
        n_steps_(p.steps()) {
    ahead_ = aheadSteps(p.lockstep(), p.options().rate_hz, lookahead);
    if (ahead_ > lookahead)
      spdlog::info("{} steps ahead, not the lookahead {}: one progress period at least", ahead_, lookahead);
    batch_ = std::max<std::uint64_t>(1, ahead_ / 2);
    state_.rules = std::move(state_rules);
    state_.setLastStep(n_steps_);  // a state beyond the final one is forged
    if (!p.lockstep()) state_.followNewest(p.stepPeriodNs());
    p.port<::uvms::PlantState>(kPlantProgressTopic).attach(*this, state_);
    telemetry_.latency = &latency_;
  }

  void start(std::int64_t now) override {
    publishThrough(ahead_);
    last_matched_ = output_matched_();
    spdlog::info("{} reader(s) matched on {}; published steps 0..{}", last_matched_, output_topic_,
                 next_ == 0 ? 0 : next_ - 1);
    wakeAt(now + kNsPerSec / 10);
  }

  void onSample(InputBase& input, std::int64_t now) override {
    if (&input != &state_) return;
    const std::uint64_t j = state_.last().step();
    if (!process().lockstep()) next_ = std::max(next_, j);  // never publish for states already past
    if (j + ahead_ + 1 >= next_ + batch_) {
      publishThrough(j + ahead_);
      latency_.add(usBetween(state_.newestArrival(), monoNs()));
    }
    telemetry_.step = j;
    progressed();
    if (j >= n_steps_) {
      final_seen_ = true;
      markDone();
    }
    (void)now;
  }

  void onWake(std::int64_t now) override {
    if (state_.any()) publishThrough(stateStep() + ahead_);  // after a held write went out
    // A reader that matched before the loop moved past step 0 gets the start window again
    // (the samples are pure functions of k, so a repeat is identical).
    const int m = output_matched_();
    if (m > last_matched_ && stateStep() == 0 && next_ > 0) {
      const std::uint64_t end = next_;
      for (std::uint64_t k = 0; k < end; ++k) publish(k);
      republished_ += end;
      spdlog::info("reader joined on {} before step 1: republished steps 0..{}", output_topic_, end - 1);
    }
    last_matched_ = m;
    wakeAt(now + kNsPerSec / 10);
  }

  bool awaitingFinalState() const override { return state_.any() && stateStep() + 1 >= n_steps_ && !done(); }
  void plantGone() override {
    final_missing_ = true;
    markDone();
  }
  void stats(nlohmann::json& j) const override {
    j["published"] = published_;
    j["republished"] = republished_;
    j["next_step"] = next_;
    j["lookahead"] = ahead_;
    j["states_received"] = state_.received();
    j["last_state_step"] = stateStep();
    j["completed"] = final_seen_ || final_missing_;
    j["final_state_missing"] = final_missing_;
    j["latency_state_to_publish"] = latency_.json();
    j["period_jitter"] = nullptr;  // event-driven: no period of its own
    j["deadline_misses"] = 0;
    j["inputs"] = {{"PlantState", state_.json()}};
  }

  /// First step not yet published: where a change takes effect.
  std::uint64_t nextStep() const { return next_; }
  /// Newest PlantState step seen (0 before any).
  std::uint64_t stateStep() const { return state_.any() ? static_cast<std::uint64_t>(state_.newest()) : 0; }

 protected:
  /// Writes the sample of step k.
  virtual void publish(std::uint64_t k) = 0;

 private:
  void publishThrough(std::uint64_t last) {
    if (n_steps_ == 0) return;
    // A refused lossless write holds the vehicle until the loop thread wrote it (its onWake
    // then goes on from here).
    if (blocked()) return;
    last = std::min(last, n_steps_ - 1);  // steps 0..N-1 have an input; N is the final state
    for (; next_ <= last; ++next_) {
      publish(next_);
      ++published_;
    }
    telemetry_.steps = next_;
  }

  LatestInput<::uvms::PlantState> state_;
  const char* output_topic_;
  std::function<int()> output_matched_;
  std::uint64_t n_steps_;
  std::uint64_t ahead_ = 1;
  std::uint64_t batch_ = 1;
  std::uint64_t next_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t republished_ = 0;
  int last_matched_ = 0;
  bool final_seen_ = false;
  bool final_missing_ = false;
  SampleSet latency_;  // PlantState j arrived -> samples through j + ahead written [us]
};

}  // namespace uvms::runtime
