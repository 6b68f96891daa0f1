#include <uvms/sim/estimator_choice.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <uvms/control/estimator_design.hpp>
#include <uvms/control/mpc.hpp>

namespace uvms::sim {

namespace {

constexpr double kTwoPi = 6.283185307179586;

std::array<estimator::AxisLoop, plant::kDof> axisLoops(const Scenario& s) {
  const mpc::MpcLaw law(s.controller.nominal, s.controller.prediction_time);
  std::array<estimator::AxisLoop, plant::kDof> loops{};
  for (int i = 0; i < plant::kDof; ++i)
    loops[static_cast<std::size_t>(i)] =
        estimator::axisLoop(law.k1(), law.k2(), s.controller.estimator.phi_e[i],
                            s.controller.estimator.phi_ed[i]);
  return loops;
}

void fillMargins(const estimator::AxisLoop& loop, double gain, EstimatorDesign& design) {
  const estimator::LoopMargins m = estimator::loopMargins(loop, gain);
  design.damping_ratio = m.damping_ratio;
  design.phase_margin = m.phase_margin;
  design.delay_margin = m.delay_margin;
  design.residual_share = estimator::residualShare(loop, gain, design.perturbation_frequency);
  const estimator::Rejection r = estimator::rejection(loop, gain);
  design.rejection_crossover = r.crossover;
  design.amplification_peak = r.peak;
}

std::string number(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

}  // namespace

double declaredPerturbationFrequency(const Scenario& s) {
  const mpc::MpcLaw law(s.controller.nominal, s.controller.prediction_time);
  double w = std::sqrt(law.k1());
  for (const DisturbanceSpec& d : s.disturbances) {
    switch (d.shape) {
      case DisturbanceShape::kSine: case DisturbanceShape::kSquare: case DisturbanceShape::kPulse:
        w = std::max(w, kTwoPi * d.frequency);
        break;
      case DisturbanceShape::kChirp:
        w = std::max(w, kTwoPi * std::max(d.frequency, d.frequency_end));
        break;
      // Steps and ramps have no frequency; noise reaches the hold rate, which no estimator
      // within the sampling limit follows.
      case DisturbanceShape::kStep: case DisturbanceShape::kRamp: case DisturbanceShape::kNoise:
        break;
    }
  }
  if (s.plant_options.mass_variation && s.plant.link_mass_amplitude > 0.0)
    w = std::max(w, s.plant.link_mass_frequency);
  for (const AxisReference& a : s.reference.axes) {
    if (a.kind == ReferenceKind::kSine || a.kind == ReferenceKind::kCosine)
      w = std::max(w, std::abs(a.omega));
    if (a.kind == ReferenceKind::kExpRise) w = std::max(w, 1.0 / a.time_constant);
  }
  return w;
}

Vec4 gainsForBandwidth(const Scenario& s, double bandwidth) {
  const auto loops = axisLoops(s);
  Vec4 g;
  for (int i = 0; i < plant::kDof; ++i)
    g[i] = estimator::gainForBandwidth(loops[static_cast<std::size_t>(i)], bandwidth);
  return g;
}

std::string chooseEstimatorGains(Scenario& s, EstimatorDesign& design) {
  const auto loops = axisLoops(s);
  design.rule_limit = design.stable_limit = design.delay_limit =
      std::numeric_limits<double>::infinity();
  for (const auto& l : loops) {
    const estimator::SamplingLimits lim = estimator::samplingLimits(l, s.dt);
    design.rule_limit = std::min(design.rule_limit, lim.rule_bandwidth);
    design.stable_limit = std::min(design.stable_limit, lim.stable_bandwidth);
    design.delay_limit = std::min(
        design.delay_limit, estimator::delayLimitedBandwidth(l, s.safety.command_timeout));
  }
  design.perturbation_frequency = declaredPerturbationFrequency(s);
  switch (design.source) {
    case EstimatorDesign::Source::kGain:
      design.bandwidth = estimator::bandwidthOf(loops[0], s.controller.estimator.gain[0]);
      fillMargins(loops[0], s.controller.estimator.gain[0], design);
      return {};
    case EstimatorDesign::Source::kAuto:
      design.bandwidth = std::min({kDecade * design.perturbation_frequency, design.delay_limit,
                                   design.rule_limit});
      break;
    case EstimatorDesign::Source::kBandwidth:
      if (!(design.requested <= design.rule_limit))
        return "must be at most " + number(design.rule_limit) + " rad/s at dt = " +
               number(s.dt) + " s (every mode keeps half its decay rate; the sampled loop is "
               "unstable above " + number(design.stable_limit) + " rad/s)";
      design.bandwidth = design.requested;
      break;
  }
  try {
    s.controller.estimator.gain = gainsForBandwidth(s, design.bandwidth);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  fillMargins(loops[0], s.controller.estimator.gain[0], design);
  return {};
}

}  // namespace uvms::sim
