#include "request_check.hpp"

#include <cmath>
#include <sstream>

namespace uvms::disturbance {

std::string formatNumber(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

namespace {
std::string num(double v) { return formatNumber(v); }

std::string bad(const std::string& field, const std::string& allowed, double got) {
  return field + ": " + allowed + " (got " + num(got) + ")";
}
}  // namespace

DisturbanceLimits limitsFor(double max_amplitude, double dt) {
  DisturbanceLimits l;
  l.max_amplitude = max_amplitude;
  // Nyquist of the control step: a faster shape is aliased by the zero-order hold.
  l.max_frequency_hz = dt > 0.0 ? 0.5 / dt : std::numeric_limits<double>::infinity();
  l.max_entries = kMaxDisturbances;
  return l;
}

bool shapeFromIdl(std::int64_t shape, sim::DisturbanceShape& out) {
  switch (shape) {
    case ::uvms::SHAPE_STEP: out = sim::DisturbanceShape::kStep; return true;
    case ::uvms::SHAPE_SINE: out = sim::DisturbanceShape::kSine; return true;
    case ::uvms::SHAPE_SQUARE: out = sim::DisturbanceShape::kSquare; return true;
    case ::uvms::SHAPE_RAMP: out = sim::DisturbanceShape::kRamp; return true;
    case ::uvms::SHAPE_PULSE: out = sim::DisturbanceShape::kPulse; return true;
    case ::uvms::SHAPE_NOISE: out = sim::DisturbanceShape::kNoise; return true;
    case ::uvms::SHAPE_CHIRP: out = sim::DisturbanceShape::kChirp; return true;
    default: return false;
  }
}

::uvms::DisturbanceShape shapeToIdl(sim::DisturbanceShape shape) {
  switch (shape) {
    case sim::DisturbanceShape::kStep: return ::uvms::SHAPE_STEP;
    case sim::DisturbanceShape::kSine: return ::uvms::SHAPE_SINE;
    case sim::DisturbanceShape::kSquare: return ::uvms::SHAPE_SQUARE;
    case sim::DisturbanceShape::kRamp: return ::uvms::SHAPE_RAMP;
    case sim::DisturbanceShape::kPulse: return ::uvms::SHAPE_PULSE;
    case sim::DisturbanceShape::kNoise: return ::uvms::SHAPE_NOISE;
    case sim::DisturbanceShape::kChirp: return ::uvms::SHAPE_CHIRP;
  }
  return ::uvms::SHAPE_STEP;
}

std::string checkAdd(const ::uvms::DisturbanceRequest& r, const DisturbanceLimits& l) {
  if (r.axis() >= static_cast<std::uint32_t>(plant::kDof))
    return "axis: must be 0..3 (x, z, pitch, link) (got " + std::to_string(r.axis()) + ")";
  sim::DisturbanceShape shape;
  if (!shapeFromIdl(static_cast<std::int64_t>(r.shape()), shape))
    return "shape: must be one of step, sine, square, ramp, pulse, noise, chirp (got " +
           std::to_string(static_cast<std::int64_t>(r.shape())) + ")";
  const std::string within =
      std::isfinite(l.max_amplitude)
          ? "must be a finite number within +-" + num(l.max_amplitude) + " [N or N m]"
          : std::string("must be a finite number [N or N m]");
  if (!(std::isfinite(r.amplitude()) && std::fabs(r.amplitude()) <= l.max_amplitude))
    return bad("amplitude", within, r.amplitude());
  if (!(std::isfinite(r.offset()) && std::fabs(r.offset()) <= l.max_amplitude))
    return bad("offset", within, r.offset());
  if (!std::isfinite(r.phase())) return bad("phase", "must be a finite number [rad]", r.phase());
  // start < 0 is "now"; a time must be finite (and below 1e9 s, far beyond any run).
  if (!(std::isfinite(r.start()) && r.start() < 1e9))
    return bad("start", "must be a finite time in [0, 1e9) [s], or < 0 for now", r.start());
  if (std::isnan(r.duration()))
    return bad("duration", "must be a number > 0 [s], or <= 0 / inf for until cleared",
               r.duration());
  const bool periodic = shape == sim::DisturbanceShape::kSine ||
                        shape == sim::DisturbanceShape::kSquare;
  const std::string fmax = std::isfinite(l.max_frequency_hz) ? num(l.max_frequency_hz) : "inf";
  if (periodic && !(std::isfinite(r.frequency_hz()) && r.frequency_hz() > 0.0 &&
                    r.frequency_hz() <= l.max_frequency_hz))
    return bad("frequency_hz", "must be in (0, " + fmax + "] [Hz] for sine and square",
               r.frequency_hz());
  if (!(std::isfinite(r.frequency_hz()) && r.frequency_hz() >= 0.0 &&
        r.frequency_hz() <= l.max_frequency_hz))
    return bad("frequency_hz", "must be in [0, " + fmax + "] [Hz]", r.frequency_hz());
  if (shape == sim::DisturbanceShape::kPulse) {
    if (!(std::isfinite(r.width()) && r.width() > 0.0))
      return bad("width", "must be a finite number > 0 [s] for pulse", r.width());
    if (r.frequency_hz() > 0.0 && r.width() > 1.0 / r.frequency_hz())
      return bad("width", "must not exceed the period 1/frequency = " +
                              num(1.0 / r.frequency_hz()) + " [s]",
                 r.width());
  }
  if (!(std::isfinite(r.frequency_end_hz()) && r.frequency_end_hz() >= 0.0 &&
        r.frequency_end_hz() <= l.max_frequency_hz))
    return bad("frequency_end_hz", "must be in [0, " + fmax + "] [Hz]", r.frequency_end_hz());
  if (shape == sim::DisturbanceShape::kChirp &&
      !(r.duration() > 0.0 && std::isfinite(r.duration())))
    return bad("duration", "must be a finite number > 0 [s] for chirp (the sweep time)",
               r.duration());
  if (shape == sim::DisturbanceShape::kRamp) {
    // amplitude is the slope: bounded only over a finite duration.
    const bool finite_duration = r.duration() > 0.0 && std::isfinite(r.duration());
    if (!finite_duration)
      return bad("duration", "must be a finite number > 0 [s] for ramp (the slope is unbounded)",
                 r.duration());
    if (std::fabs(r.amplitude()) * r.duration() + std::fabs(r.offset()) > l.max_amplitude)
      return bad("amplitude", "for ramp |slope| * duration + |offset| must be <= " +
                                  num(l.max_amplitude) + " [N or N m]",
                 r.amplitude());
  }
  return {};
}

sim::DisturbanceSpec toSpec(const ::uvms::DisturbanceRequest& r, double start_now,
                            const std::string& id) {
  sim::DisturbanceSpec s;
  s.id = id;
  s.axis = static_cast<int>(r.axis());
  shapeFromIdl(static_cast<std::int64_t>(r.shape()), s.shape);
  s.amplitude = r.amplitude();
  s.frequency = r.frequency_hz();
  s.frequency_end = r.frequency_end_hz();
  s.phase = r.phase();
  s.offset = r.offset();
  s.start = r.start() < 0.0 ? start_now : r.start();
  s.duration = r.duration() > 0.0 ? r.duration() : HUGE_VAL;  // <= 0: until cleared
  s.pulse_width = r.width();
  s.seed = r.seed();
  return s;
}

}  // namespace uvms::disturbance
