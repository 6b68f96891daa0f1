#pragma once
/// @file The joining, waiting and staleness rules of a step consumer (fuzzy, mpc, the
/// lockstep plant, Drake's input ports): the inputs step k needs, and the clock's policy.
///
/// Lockstep: step k runs once every needed input holds its sample (or promise) for k
/// exactly; steps run in order, none is skipped. Real time: a new sample of the trigger
/// input (the plant state of step k) starts step k; each other input is used for k if it
/// holds k, else it is waited for at most `wait` after the trigger arrived, else its newest
/// sample is used while at most `max_age` steps older, else the step runs without it when
/// optional, and waits for it otherwise. A newer trigger supersedes a step still waiting
/// (counted). No DDS and no clock reads here: `now` is given, so the rules are unit-tested.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <uvms/runtime/inputs.hpp>
#include <uvms/runtime/options.hpp>
#include <uvms/runtime/stats.hpp>

namespace uvms::runtime {

/// How a needed input is used by the real-time clock.
struct Staleness {
  std::int64_t wait_ns = 0;  ///< step k waits this long for the input's sample k
  std::uint64_t max_age = std::numeric_limits<std::uint64_t>::max();  ///< [steps]
  bool optional = false;     ///< none usable: run without it (else the step waits)
};

class Join {
 public:
  /// n_steps: the run's N (steps 0..N-1; the final state N ends it). step_ns: real time, the
  /// shortest wall-clock period of a step (it moves the inputs' windows, StepWindow).
  Join(ClockMode clock, std::uint64_t n_steps, std::int64_t step_ns = 0)
      : clock_(clock), n_steps_(n_steps), step_ns_(step_ns) {}

  /// Declares an input step k needs when needed(k) (null: every step). Checked in
  /// declaration order, so a `needed` may rely on an input declared before it.
  void need(InputBase& in, std::function<bool(std::uint64_t)> needed = nullptr, Staleness rt = Staleness{});
  /// Real time: the input whose new sample starts its step (declare it with need() too).
  void trigger(InputBase& in) { trigger_ = &in; }
  /// Lockstep: step k also waits until `in` reached step k - lag (its newest step; one
  /// refused as already done counts). An input the step does not need (the compensation at
  /// weight zero) comes from a consumer off the critical path; unbounded, the loop could run
  /// past that consumer's window, its states would be refused and lost, and the loop would
  /// stall for good once the input is needed again. Real time: no effect.
  void bound(InputBase& in, std::uint64_t lag) { bounds_.push_back(Bound{&in, lag}); }

  /// Runs every step due now: fn(k) with each input's use() set for k. blocked: the vehicle
  /// cannot publish (an output is pending), so nothing runs. Returns the time [ns, monotonic]
  /// to call again at the latest, 0 when the next sample will do.
  std::int64_t advance(std::int64_t now, bool blocked, const std::function<void(std::uint64_t)>& fn);

  /// The next step to run (lockstep) / after the last one run (real time).
  std::uint64_t next() const { return next_; }
  std::uint64_t steps() const { return steps_; }
  bool lastStepDone() const { return n_steps_ > 0 && next_ >= n_steps_; }
  /// The needed inputs step next() still lacks ("PlantState Reference"; a bound not yet
  /// reached as "Compensation(872)"), "" if none.
  std::string waitingFor() const;
  /// A one-line account of the inputs for diagnostics: "newest: PlantState 41, Reference 48".
  std::string newestSteps() const;
  /// {"steps", "superseded", "inputs": {name: {received, accepted, rejected, exact, older,
  ///  none, waited}}, "compute_us", "latency_us", "period_us"}
  nlohmann::json json() const;

  /// Per input, how often each use was made (real time: older/none are the stale/missing).
  struct Uses {
    std::uint64_t exact = 0;
    std::uint64_t older = 0;
    std::uint64_t none = 0;
    std::uint64_t waited = 0;   ///< steps that waited for it past their trigger
    std::uint64_t episodes = 0; ///< times it went from usable to none (optional inputs)
  };
  const Uses& uses(const InputBase& in) const;
  std::uint64_t superseded() const { return superseded_; }
  SampleSet& compute() { return compute_; }
  SampleSet& latency() { return latency_; }
  const SampleSet& latency() const { return latency_; }

 private:
  struct Need {
    InputBase* input;
    std::function<bool(std::uint64_t)> needed;
    Staleness rt;
    Uses uses;
    bool late = false;   // real time: it missed its wait last time, so arm the wait precisely
    bool absent = false; // real time: the last step ran without it
  };
  struct Bound {
    InputBase* input;
    std::uint64_t lag;
    bool holds(std::uint64_t k) const {
      return k <= lag || (input->newest() >= 0 && static_cast<std::uint64_t>(input->newest()) >= k - lag);
    }
  };
  std::int64_t advanceLockstep(std::int64_t now, const std::function<void(std::uint64_t)>& fn);
  std::int64_t advanceRealtime(std::int64_t now, const std::function<void(std::uint64_t)>& fn);
  void run(std::uint64_t k, std::int64_t ready_ns, std::int64_t now, const std::function<void(std::uint64_t)>& fn);

  ClockMode clock_;
  std::uint64_t n_steps_;
  std::int64_t step_ns_;
  std::vector<Need> needs_;
  std::vector<Bound> bounds_;
  InputBase* trigger_ = nullptr;
  std::uint64_t next_ = 0;
  std::uint64_t steps_ = 0;
  bool pending_ = false;
  std::uint64_t pending_step_ = 0;
  std::int64_t pending_since_ = 0;
  std::uint64_t superseded_ = 0;
  std::int64_t last_step_ns_ = 0;
  SampleSet compute_;
  SampleSet latency_;
  SampleSet period_;
};

}  // namespace uvms::runtime
