#pragma once
/// @file The plant's progress stream (kPlantProgressTopic): the plant's state every P steps,
/// the clock of the services off the critical path (reference, disturbance, supervisor).
/// They react to the plant only every few steps anyway (a publisher ahead writes a batch
/// of half its lookahead at a time), so a state at every step cost them and the plant a DDS
/// delivery per step for nothing. P is that half lookahead: with the default (8 steps in
/// lockstep, 8 ms in real time) a publisher answering progress j is still P steps ahead of
/// the controllers when progress j + P comes, the margin it had with every state.
#include <algorithm>
#include <cstdint>

namespace uvms::runtime {

/// Default lookahead of the publishers ahead and of the supervisor's promise [steps].
inline constexpr std::uint64_t kDefaultLookahead = 8;
/// Real-time runs publish at most this far ahead of the newest state [s].
inline constexpr double kRealtimeAheadS = 0.008;

/// Steps a publisher asks to run ahead: lockstep its lookahead; real time the steps of
/// kRealtimeAheadS at the loop rate, within 1..lookahead (8 at 1 kHz, 1 at 100 Hz).
inline std::uint64_t requestedAhead(bool lockstep, double rate_hz, std::uint64_t lookahead) {
  if (lockstep) return std::max<std::uint64_t>(1, lookahead);
  return std::clamp<std::uint64_t>(static_cast<std::uint64_t>(rate_hz * kRealtimeAheadS + 1e-9), 1,
                                   std::max<std::uint64_t>(1, lookahead));
}

/// Steps between two progress samples: half the default lookahead, at least 1 (every
/// state at 100 Hz, every 4th at 1 kHz and in lockstep).
inline std::uint64_t progressPeriod(bool lockstep, double rate_hz) {
  return std::max<std::uint64_t>(1, requestedAhead(lockstep, rate_hz, kDefaultLookahead) / 2);
}

/// Steps ahead in force: never fewer than one progress period, or a publisher answering
/// progress j would not have written what the controllers need before progress j + P,
/// which in lockstep cannot come without it.
inline std::uint64_t aheadSteps(bool lockstep, double rate_hz, std::uint64_t lookahead) {
  return std::max(requestedAhead(lockstep, rate_hz, lookahead), progressPeriod(lockstep, rate_hz));
}

/// Whether state k goes out on the progress stream too: state 0 (the start), every state at
/// least P after the last one sent (a real-time pause skips steps, so not k % P), and the
/// final state N (everyone ends on it).
inline bool progressDue(std::uint64_t k, bool any_sent, std::uint64_t last_sent, std::uint64_t period,
                        std::uint64_t final_step) {
  return !any_sent || k >= final_step || k >= last_sent + period;
}

}  // namespace uvms::runtime
