#include <uvms/sim/disturbance.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace uvms::sim {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;

std::string bad(const char* field, const char* allowed, double got) {
  std::ostringstream os;
  os.precision(17);
  os << field << ": " << allowed << " (got " << got << ")";
  return os.str();
}

// splitmix64 finaliser: a bijective, well-mixed 64-bit hash.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Uniform in (0, 1): 53 random bits, offset by half an ulp so log() never sees 0.
double unit(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

// Fraction of a period elapsed at local time tau, in [0, 1).
double cyclePosition(double tau, double frequency, double phase) {
  const double c = tau * frequency + phase / kTwoPi;
  return c - std::floor(c);
}
}  // namespace

double gaussianHash(std::uint64_t seed, std::int64_t counter) {
  const std::uint64_t h1 = mix(mix(seed) ^ static_cast<std::uint64_t>(counter));
  const std::uint64_t h2 = mix(h1);
  // Box-Muller: two uniforms from one counter, one normal kept.
  return std::sqrt(-2.0 * std::log(unit(h1))) * std::cos(kTwoPi * unit(h2));
}

double DisturbanceSpec::at(double t) const {
  if (!(t >= start) || t - start >= duration) return 0.0;
  const double tau = t - start;
  switch (shape) {
    case DisturbanceShape::kStep:
      return offset + amplitude;
    case DisturbanceShape::kSine:
      return offset + amplitude * std::sin(kTwoPi * frequency * tau + phase);
    case DisturbanceShape::kSquare:
      return offset + (cyclePosition(tau, frequency, phase) < 0.5 ? amplitude : -amplitude);
    case DisturbanceShape::kRamp:
      return offset + amplitude * tau;
    case DisturbanceShape::kPulse: {
      const double in_period =
          frequency > 0.0 ? cyclePosition(tau, frequency, 0.0) / frequency : tau;
      return offset + (in_period < pulse_width ? amplitude : 0.0);
    }
    case DisturbanceShape::kNoise: {
      const auto counter = static_cast<std::int64_t>(std::floor(t * sample_rate));
      return offset + amplitude * gaussianHash(seed, counter);
    }
    case DisturbanceShape::kChirp: {
      const double sweep = (frequency_end - frequency) / (2.0 * duration);
      return offset + amplitude * std::sin(kTwoPi * (frequency + sweep * tau) * tau + phase);
    }
  }
  return 0.0;
}

const char* shapeName(DisturbanceShape shape) {
  switch (shape) {
    case DisturbanceShape::kStep: return "step";
    case DisturbanceShape::kSine: return "sine";
    case DisturbanceShape::kSquare: return "square";
    case DisturbanceShape::kRamp: return "ramp";
    case DisturbanceShape::kPulse: return "pulse";
    case DisturbanceShape::kNoise: return "noise";
    case DisturbanceShape::kChirp: return "chirp";
  }
  return "?";
}

bool parseShape(std::string_view name, DisturbanceShape& shape) {
  for (DisturbanceShape s : {DisturbanceShape::kStep, DisturbanceShape::kSine,
                             DisturbanceShape::kSquare, DisturbanceShape::kRamp,
                             DisturbanceShape::kPulse, DisturbanceShape::kNoise,
                             DisturbanceShape::kChirp}) {
    if (name == shapeName(s)) {
      shape = s;
      return true;
    }
  }
  return false;
}

bool parseAxis(std::string_view name, int& axis) {
  for (int i = 0; i < plant::kDof; ++i) {
    if (name == plant::kAxisNames[i]) {
      axis = i;
      return true;
    }
  }
  return false;
}

std::string validate(const DisturbanceSpec& s) {
  if (s.id.empty()) return "id: must be a non-empty string (got \"\")";
  if (s.axis < 0 || s.axis >= plant::kDof) {
    std::ostringstream os;
    os << "axis: must be one of x, z, pitch, link (got index " << s.axis << ")";
    return os.str();
  }
  switch (s.shape) {
    case DisturbanceShape::kStep: case DisturbanceShape::kSine: case DisturbanceShape::kSquare:
    case DisturbanceShape::kRamp: case DisturbanceShape::kPulse: case DisturbanceShape::kNoise:
    case DisturbanceShape::kChirp:
      break;
    default:
      return "shape: must be one of step, sine, square, ramp, pulse, noise, chirp";
  }
  if (!std::isfinite(s.amplitude)) return bad("amplitude", "must be a finite number", s.amplitude);
  if (!std::isfinite(s.offset)) return bad("offset", "must be a finite number", s.offset);
  if (!std::isfinite(s.phase)) return bad("phase", "must be a finite number [rad]", s.phase);
  if (!(std::isfinite(s.start) && s.start >= 0.0))
    return bad("start", "must be a finite number >= 0 [s]", s.start);
  if (!(s.duration > 0.0)) return bad("duration", "must be a number > 0 or inf [s]", s.duration);
  const bool periodic = s.shape == DisturbanceShape::kSine || s.shape == DisturbanceShape::kSquare;
  if (periodic && !(std::isfinite(s.frequency) && s.frequency > 0.0))
    return bad("frequency", "must be a finite number > 0 [Hz] for sine and square", s.frequency);
  if (!(std::isfinite(s.frequency) && s.frequency >= 0.0))
    return bad("frequency", "must be a finite number >= 0 [Hz]", s.frequency);
  if (s.shape == DisturbanceShape::kPulse) {
    if (!(std::isfinite(s.pulse_width) && s.pulse_width > 0.0))
      return bad("pulse_width", "must be a finite number > 0 [s] for pulse", s.pulse_width);
    if (s.frequency > 0.0 && s.pulse_width > 1.0 / s.frequency)
      return bad("pulse_width", "must not exceed the period 1/frequency [s]", s.pulse_width);
  }
  if (!(std::isfinite(s.frequency_end) && s.frequency_end >= 0.0))
    return bad("frequency_end", "must be a finite number >= 0 [Hz]", s.frequency_end);
  if (s.shape == DisturbanceShape::kChirp) {
    if (!std::isfinite(s.duration))
      return bad("duration", "must be finite for chirp (the sweep time) [s]", s.duration);
    if (!(s.frequency_end > 0.0 || s.frequency > 0.0))
      return bad("frequency_end", "must be > 0 [Hz] for chirp when frequency is 0",
                 s.frequency_end);
  }
  if (s.shape == DisturbanceShape::kNoise &&
      !(std::isfinite(s.sample_rate) && s.sample_rate > 0.0))
    return bad("sample_rate", "must be a finite number > 0 [Hz] for noise", s.sample_rate);
  return {};
}

std::string DisturbanceSchedule::add(const DisturbanceSpec& spec) {
  std::string err = validate(spec);
  if (!err.empty()) return err;
  for (const auto& s : specs_)
    if (s.id == spec.id) return "id: already used (got \"" + spec.id + "\")";
  specs_.push_back(spec);
  return {};
}

bool DisturbanceSchedule::clear(std::string_view id) {
  auto it = std::find_if(specs_.begin(), specs_.end(), [&](const auto& s) { return s.id == id; });
  if (it == specs_.end()) return false;
  specs_.erase(it);
  return true;
}

int DisturbanceSchedule::clearAxis(int axis) {
  const auto before = specs_.size();
  specs_.erase(std::remove_if(specs_.begin(), specs_.end(),
                              [&](const auto& s) { return s.axis == axis; }),
               specs_.end());
  return static_cast<int>(before - specs_.size());
}

int DisturbanceSchedule::removeEnded(double t) {
  const auto before = specs_.size();
  specs_.erase(std::remove_if(specs_.begin(), specs_.end(),
                              [&](const auto& s) { return s.endedBy(t); }),
               specs_.end());
  return static_cast<int>(before - specs_.size());
}

Vec4 DisturbanceSchedule::at(double t) const {
  Vec4 d = Vec4::Zero();
  for (const auto& s : specs_) d[s.axis] += s.at(t);
  return d;
}

}  // namespace uvms::sim
