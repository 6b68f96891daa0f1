#pragma once
/// @file Joins the per-step DDS streams (state, reference, command, compensation,
/// disturbance) into sim::Sample rows, in step order, so a distributed run is written in
/// exactly the CSV format of the in-process run (uvms::io::CsvWriter). No DDS entity here:
/// the joiner only sees IDL samples, so uvms-recorder and `uvmsctl record` share it.
#include <cstdint>
#include <vector>

#include <uvms/sim/runner.hpp>

#include "uvms.h"

namespace uvms::recording {

enum class Clock { kLockstep, kRealtime };

struct JoinOptions {
  Clock clock = Clock::kLockstep;
  /// N = duration / dt: PlantState(N) ends the run (rows 0 .. N-1). 0 = unbounded.
  long final_step = 0;
  /// Steps buffered ahead of the oldest open row (reference/disturbance run ahead by the
  /// look-ahead W). A sample beyond the window is refused (the caller holds it: back-pressure).
  long window = 4096;
  /// Lockstep: a row whose command has weight 0 (the MPC did not wait for the compensation)
  /// waits for its Compensation until the state this many steps later arrived, then is
  /// written with zero compensation (counted in missing_compensation).
  long compensation_lag = 1000;
  /// Realtime: a row is closed once the state this many steps later arrived; missing parts
  /// hold the previous row's values (counted in incomplete_rows).
  long realtime_lag = 50;
};

struct JoinCounters {
  long rows = 0;                  ///< rows written to the sink
  long incomplete_rows = 0;       ///< rows written with a part missing (held or zero)
  long missing_compensation = 0;  ///< rows written without their Compensation
  long skipped_rows = 0;          ///< realtime: steps without a state (no row written)
  long joined_at = 0;             ///< realtime: the step a late recorder started at (0: start)
  long stale = 0;                 ///< samples for a step already written (ignored)
  long duplicates = 0;            ///< a second sample of one stream for one step (ignored)
};

/// Step-ordered join with a fixed ring of open rows (allocated once: memory stays flat).
class StepJoiner {
 public:
  StepJoiner(const JoinOptions& options, sim::SampleSink& sink);

  /// True if a sample of this step can be taken now (not beyond the window).
  bool accepts(std::uint64_t step) const;
  /// Realtime, before anything was taken: a first sample at least realtime_lag steps past
  /// the start means the recorder joined a running loop, so the join starts at its step
  /// (otherwise a loop more than `window` steps old would be refused for ever, and a younger
  /// one would count its past steps as skipped). Call before accepts(); true if it moved.
  /// The first row written after a late join is then one with every part its mode needs.
  bool joinLate(std::uint64_t step);
  /// Each add stores one stream's part of its step's row and writes every row that became
  /// complete. Precondition: accepts(step) (otherwise the sample is refused: returns false).
  bool add(const ::uvms::PlantState& s);
  bool add(const ::uvms::Reference& s);
  bool add(const ::uvms::ActuatorCommand& s);
  bool add(const ::uvms::Compensation& s);
  bool add(const ::uvms::DisturbanceApplied& s);

  /// Writes every open row that has a state, whatever else it lacks (end of run/stop).
  void finish();

  /// Lockstep: every row 0..N-1 written and PlantState(N) seen.
  bool done() const;
  bool final_state_seen() const { return final_seen_; }
  long next_step() const { return next_; }
  long newest_state_step() const { return newest_state_; }
  const JoinCounters& counters() const { return counters_; }

 private:
  /// kApplied: the torque applied over the step, carried by the next step's state.
  enum Part : unsigned {
    kState = 1, kRef = 2, kCmd = 4, kComp = 8, kDist = 16, kApplied = 32, kAll = 63
  };
  void addApplied(const ::uvms::PlantState& s);
  struct Slot {
    long step = -1;
    unsigned have = 0;
    sim::Sample sample;
  };
  Slot* open(std::uint64_t step, unsigned part);
  bool complete(const Slot& slot) const;
  /// Realtime late join: the first row needs state, reference, command and disturbance, and
  /// the compensation when its weight is not 0 (rows before it are skipped).
  bool firstRowComplete(const Slot& slot) const;
  void emit(Slot& slot);
  void drain();

  JoinOptions options_;
  sim::SampleSink& sink_;
  std::vector<Slot> slots_;
  long next_ = 0;           // oldest row not yet written
  long newest_state_ = -1;  // largest state step seen
  bool final_seen_ = false;
  bool taken_ = false;      // any sample taken (joinLate decides on the first one only)
  bool joined_late_ = false;
  sim::Sample held_;  // previous row (realtime hold)
  JoinCounters counters_;
};

/// uvms::Mode -> the CSV's mode column (HOLD is logged as mpc: the compensation is off).
sim::Mode toSimMode(::uvms::Mode mode);

}  // namespace uvms::recording
