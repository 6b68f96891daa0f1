#pragma once
/// @file External disturbances (generalised forces) as pure functions of time, shared by
/// the in-process runner, the disturbance-injector service and `uvmsctl inject`.
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <uvms/plant/model.hpp>

namespace uvms::sim {

using plant::Vec4;

enum class DisturbanceShape { kStep, kSine, kSquare, kRamp, kPulse, kNoise, kChirp };

/// One disturbance on one axis. With tau = t - start (local time) and the window
/// start <= t < start + duration, the value is offset + shape(tau); outside it, 0:
/// - step:   amplitude
/// - sine:   amplitude sin(2 pi frequency tau + phase)
/// - square: +amplitude for the first half of each period, -amplitude for the second
///           (phase shifts it by phase / (2 pi) periods)
/// - ramp:   amplitude * tau (amplitude is the slope, [unit/s])
/// - pulse:  amplitude during the first pulse_width seconds of each period
///           (frequency 0: a single pulse)
/// - noise:  amplitude * n, n ~ N(0, 1) held over each 1/sample_rate interval of absolute
///           time: n = gauss(hash(seed, floor(t * sample_rate))), so every process computes
///           the same value at the same t, in any call order.
/// - chirp:  amplitude sin(2 pi (f0 tau + (f1 - f0) tau^2 / (2 duration)) + phase): the
///           frequency sweeps linearly from f0 = frequency to f1 = frequency_end over the
///           (finite) duration.
/// Units of amplitude/offset: [N] for X, Z, [N m] for pitch, link.
struct DisturbanceSpec {
  std::string id;
  int axis = plant::kX;  ///< plant::Axis
  DisturbanceShape shape = DisturbanceShape::kStep;
  double amplitude = 0.0;
  double frequency = 0.0;  ///< [Hz]; the period is 1 / frequency
  double frequency_end = 0.0;  ///< [Hz] (chirp: frequency at the end of the duration)
  double phase = 0.0;      ///< [rad]
  double offset = 0.0;
  double start = 0.0;                                          ///< [s]
  double duration = std::numeric_limits<double>::infinity();  ///< [s] > 0; inf = until cleared
  double pulse_width = 0.0;                                    ///< [s] (pulse)
  std::uint64_t seed = 0;                                      ///< (noise)
  double sample_rate = 100.0;                                  ///< [Hz] (noise)

  /// Value of this disturbance at absolute time t [s]. Pure, allocates nothing.
  double at(double t) const;
  /// True when the window has closed by t [s] (t - start >= duration): 0 at every t' >= t.
  bool endedBy(double t) const { return t - start >= duration; }
};

const char* shapeName(DisturbanceShape shape);
bool parseShape(std::string_view name, DisturbanceShape& shape);
/// Axis index from "x", "z", "pitch", "link"; false otherwise.
bool parseAxis(std::string_view name, int& axis);

/// Empty when the spec is valid, else one line naming the field and the allowed range,
/// e.g. "duration: must be a number > 0 or inf (got -1)".
std::string validate(const DisturbanceSpec& spec);

/// Standard normal sample from the counter-based hash of (seed, counter).
double gaussianHash(std::uint64_t seed, std::int64_t counter);

/// A set of disturbances keyed by id. at(t) is a pure function of t and the set.
class DisturbanceSchedule {
 public:
  /// Empty on success; otherwise the validation error, or "id: already used (got <id>)".
  std::string add(const DisturbanceSpec& spec);
  /// Removes the one with this id; false if none.
  bool clear(std::string_view id);
  /// Removes every disturbance on an axis; returns how many.
  int clearAxis(int axis);
  void clearAll() { specs_.clear(); }
  /// Removes every disturbance whose window has closed by time t [s] (t - start >= duration),
  /// i.e. one that contributes 0 at every time >= t; returns how many. at(t') for t' >= t is
  /// unchanged, bit for bit (the removed terms were +0).
  int removeEnded(double t);
  const std::vector<DisturbanceSpec>& list() const { return specs_; }

  /// Sum of all disturbances at t [s]: generalised forces, size 4 [N, N, N m, N m].
  /// Allocates nothing.
  Vec4 at(double t) const;

 private:
  std::vector<DisturbanceSpec> specs_;
};

}  // namespace uvms::sim
