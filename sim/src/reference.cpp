#include <uvms/sim/reference.hpp>

#include <cmath>
#include <sstream>

namespace uvms::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;

std::string bad(const char* field, const char* allowed, double got) {
  std::ostringstream os;
  os.precision(17);
  os << field << ": " << allowed << " (got " << got << ")";
  return os.str();
}
}  // namespace

void AxisReference::evaluate(double t, double& q, double& qd, double& qdd) const {
  switch (kind) {
    case ReferenceKind::kConstant:
      q = offset;
      qd = 0.0;
      qdd = 0.0;
      return;
    case ReferenceKind::kSine: {
      const double a = omega * t + phase;
      q = amplitude * std::sin(a) + offset;
      qd = amplitude * omega * std::cos(a);
      qdd = -amplitude * omega * omega * std::sin(a);
      return;
    }
    case ReferenceKind::kCosine: {
      const double a = omega * t + phase;
      q = amplitude * std::cos(a) + offset;
      qd = -amplitude * omega * std::sin(a);
      qdd = -amplitude * omega * omega * std::cos(a);
      return;
    }
    case ReferenceKind::kExpRise: {
      const double decay = std::exp(-t / time_constant);
      q = amplitude * (1.0 - decay) + offset;
      qd = amplitude * decay / time_constant;
      qdd = -amplitude * decay / (time_constant * time_constant);
      return;
    }
  }
}

void ReferenceSpec::evaluate(double t, control::Reference& r) const {
  for (int i = 0; i < kDof; ++i) axes[i].evaluate(t, r.q[i], r.qd[i], r.qdd[i]);
}

ReferenceSpec ReferenceSpec::paper() {
  ReferenceSpec s;
  s.axes[plant::kX] = AxisReference{ReferenceKind::kSine, 1.0, kPi / 5.0, 0.0, 0.0, 1.0};
  s.axes[plant::kZ] = AxisReference{ReferenceKind::kCosine, 1.0, kPi / 5.0, 0.0, 0.0, 1.0};
  s.axes[plant::kPitch] = AxisReference{ReferenceKind::kExpRise, kPi, 0.0, 0.0, 0.0, 2.0};
  s.axes[plant::kLink] = s.axes[plant::kPitch];
  return s;
}

const char* referenceKindName(ReferenceKind kind) {
  switch (kind) {
    case ReferenceKind::kConstant: return "constant";
    case ReferenceKind::kSine: return "sine";
    case ReferenceKind::kCosine: return "cosine";
    case ReferenceKind::kExpRise: return "exp_rise";
  }
  return "?";
}

bool parseReferenceKind(std::string_view name, ReferenceKind& kind) {
  for (ReferenceKind k : {ReferenceKind::kConstant, ReferenceKind::kSine, ReferenceKind::kCosine,
                          ReferenceKind::kExpRise}) {
    if (name == referenceKindName(k)) {
      kind = k;
      return true;
    }
  }
  return false;
}

std::string validate(const AxisReference& a) {
  if (!std::isfinite(a.amplitude)) return bad("amplitude", "must be a finite number", a.amplitude);
  if (!std::isfinite(a.omega)) return bad("omega", "must be a finite number [rad/s]", a.omega);
  if (!std::isfinite(a.phase)) return bad("phase", "must be a finite number [rad]", a.phase);
  if (!std::isfinite(a.offset)) return bad("offset", "must be a finite number", a.offset);
  if (!(std::isfinite(a.time_constant) && a.time_constant > 0.0))
    return bad("time_constant", "must be a finite number > 0 [s]", a.time_constant);
  return {};
}

}  // namespace uvms::sim
