#include <uvms/control/fuzzy.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace uvms::fuzzy {

namespace {

// Per active output term the clipped triangle has at most four breakpoints (a, the rise
// reaching w, the fall leaving w, c); plus the two ends of the integration range.
constexpr int kMaxBreaks = 4 * kTerms + 2;
// Crossings inside one interval: at most one per pair of lines, plus its two ends.
constexpr int kMaxSub = kTerms * (kTerms - 1) / 2 + 2;

double clampUnit(double x) { return std::min(1.0, std::max(-1.0, x)); }

// Insertion sort: the arrays hold at most kMaxBreaks (30) values, usually about 14.
void sortSmall(double* v, int n) {
  for (int i = 1; i < n; ++i) {
    const double x = v[i];
    int j = i - 1;
    while (j >= 0 && v[j] > x) {
      v[j + 1] = v[j];
      --j;
    }
    v[j + 1] = x;
  }
}

// Exact integrals of a linear function going from m0 at x0 to m1 at x1: area and first moment.
void integrateLinear(double x0, double x1, double m0, double m1, double& area, double& moment) {
  const double h = x1 - x0;
  area += 0.5 * h * (m0 + m1);
  moment += h / 6.0 * (x0 * (2.0 * m0 + m1) + x1 * (m0 + 2.0 * m1));
}

std::string describe(const char* set, int k, const Triangle& t) {
  std::ostringstream os;
  os << "fuzzy::EngineConfig: " << set << "[" << kTermNames[k] << "] = (" << t.a << ", " << t.b
     << ", " << t.c << ") is invalid: need finite a <= b <= c with a < c";
  return os.str();
}

void validateTerms(const char* set, const TermSet& terms) {
  for (int k = 0; k < kTerms; ++k) {
    const Triangle& t = terms[k];
    const bool finite = std::isfinite(t.a) && std::isfinite(t.b) && std::isfinite(t.c);
    if (!finite || !(t.a <= t.b) || !(t.b <= t.c) || !(t.a < t.c)) {
      throw std::invalid_argument(describe(set, k, t));
    }
  }
}

const EngineConfig& validated(const EngineConfig& c) {
  validateTerms("e_terms", c.e_terms);
  validateTerms("edot_terms", c.edot_terms);
  validateTerms("output_terms", c.output_terms);
  if (!std::isfinite(c.output_min) || !std::isfinite(c.output_max) ||
      !(c.output_min < c.output_max)) {
    std::ostringstream os;
    os << "fuzzy::EngineConfig: output range [" << c.output_min << ", " << c.output_max
       << "] is invalid: need finite output_min < output_max";
    throw std::invalid_argument(os.str());
  }
  for (int i = 0; i < kTerms; ++i) {
    for (int j = 0; j < kTerms; ++j) {
      const int r = c.rules[i][j];
      if (r < 0 || r >= kTerms) {
        std::ostringstream os;
        os << "fuzzy::EngineConfig: rules[edot " << kTermNames[i] << "][e " << kTermNames[j]
           << "] = " << r << " is not a term index: allowed 0.." << kTerms - 1 << " (NB..PB)";
        throw std::invalid_argument(os.str());
      }
    }
  }
  return c;
}

void validateRange(const char* name, const Vec4& v, bool positive) {
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(v(i)) || (positive && !(v(i) > 0.0))) {
      std::ostringstream os;
      os << "fuzzy::CompensatorConfig: " << name << "(" << i << ") = " << v(i)
         << " is invalid: need " << (positive ? "finite and > 0" : "finite");
      throw std::invalid_argument(os.str());
    }
  }
}

const CompensatorConfig& validated(const CompensatorConfig& c) {
  validateRange("e_range", c.e_range, true);
  validateRange("edot_range", c.edot_range, true);
  validateRange("gain", c.gain, false);
  return c;
}

}  // namespace

double Triangle::operator()(double x) const {
  if (x < a || x > c) return 0.0;
  if (x == b) return 1.0;  // also covers a == b or b == c (vertical edge) without 0/0
  if (x < b) return (x - a) / (b - a);
  return (c - x) / (c - b);
}

TermSet EngineConfig::uniformTerms() {
  TermSet t{};
  for (int k = 0; k < kTerms; ++k) {
    const double peak = (k - 3) / 3.0;
    t[k] = Triangle{peak - 1.0 / 3.0, peak, peak + 1.0 / 3.0};
  }
  return t;
}

RuleTable EngineConfig::paperRules() {
  // Table 2 as printed, rows edot, columns e (see docs/fuzzy.md for the odd entries).
  return RuleTable{{
      {kNB, kNB, kNB, kNB, kNM, kNS, kPS},  // edot NB
      {kNB, kNM, kNM, kNM, kNS, kZE, kPS},  // edot NM
      {kNB, kNM, kNS, kNS, kZE, kPS, kPM},  // edot NS
      {kNM, kNM, kNS, kZE, kPS, kPM, kPM},  // edot ZE
      {kNS, kNS, kZE, kPS, kPS, kPM, kPB},  // edot PS
      {kNS, kZE, kPS, kPM, kPM, kPM, kNB},  // edot PM
      {kZE, kPS, kPM, kPB, kPB, kPB, kZE},  // edot PB
  }};
}

EngineConfig EngineConfig::paperDefault() {
  EngineConfig c;
  c.e_terms = uniformTerms();
  c.edot_terms = uniformTerms();
  c.output_terms = uniformTerms();
  c.output_min = -1.0;
  c.output_max = 1.0;
  c.rules = paperRules();
  return c;
}

MamdaniEngine::MamdaniEngine(const EngineConfig& config) : config_(validated(config)) {
  for (int k = 0; k < kTerms; ++k) {
    const Triangle& t = config_.output_terms[k];
    inv_rise_[k] = t.b > t.a ? 1.0 / (t.b - t.a) : 0.0;
    inv_fall_[k] = t.c > t.b ? 1.0 / (t.c - t.b) : 0.0;
  }
}

Strengths MamdaniEngine::strengths(double e, double edot) const {
  Strengths w{};
  if (std::isnan(e) || std::isnan(edot)) return w;
  e = clampUnit(e);
  edot = clampUnit(edot);
  // Only the terms that fire matter: two per input on the uniform grid.
  std::array<double, kTerms> mu_e{};
  std::array<int, kTerms> idx_e{};
  int n_e = 0;
  for (int j = 0; j < kTerms; ++j) {
    const double m = config_.e_terms[j](e);
    if (m > 0.0) {
      mu_e[n_e] = m;
      idx_e[n_e++] = j;
    }
  }
  for (int i = 0; i < kTerms; ++i) {
    const double m_d = config_.edot_terms[i](edot);
    if (!(m_d > 0.0)) continue;
    const auto& row = config_.rules[i];
    for (int n = 0; n < n_e; ++n) {
      double& wk = w[row[idx_e[n]]];
      wk = std::max(wk, std::min(m_d, mu_e[n]));
    }
  }
  return w;
}

double MamdaniEngine::centroid(const Strengths& w) const {
  const double lo = config_.output_min;
  const double hi = config_.output_max;

  // Active terms with their clipped-triangle geometry.
  std::array<int, kTerms> act{};
  std::array<double, kTerms> wa{};
  int n_act = 0;
  std::array<double, kMaxBreaks> xs{};
  int n_x = 0;
  xs[n_x++] = lo;
  xs[n_x++] = hi;
  for (int k = 0; k < kTerms; ++k) {
    const double wk = std::min(w[k], 1.0);
    if (!(wk > 0.0)) continue;
    const Triangle& t = config_.output_terms[k];
    act[n_act] = k;
    wa[n_act++] = wk;
    const double pts[4] = {t.a, t.a + wk * (t.b - t.a), t.c - wk * (t.c - t.b), t.c};
    for (double p : pts) {
      if (p > lo && p < hi) xs[n_x++] = p;
    }
  }
  if (n_act == 0) return 0.0;
  sortSmall(xs.data(), n_x);

  double area = 0.0;
  double moment = 0.0;
  // Between consecutive breakpoints each clipped term is one linear piece, so the aggregated
  // set is the upper envelope of at most n_act lines: split further where two lines cross.
  std::array<double, kTerms> v0{};  // each live line's value at x0+ ...
  std::array<double, kTerms> v1{};  // ... and at x1-
  std::array<double, kMaxSub> ts{};
  for (int s = 0; s + 1 < n_x; ++s) {
    const double x0 = xs[s];
    const double x1 = xs[s + 1];
    if (!(x1 > x0)) continue;
    const double xm = 0.5 * (x0 + x1);
    int n_l = 0;
    for (int n = 0; n < n_act; ++n) {
      const int k = act[n];
      const Triangle& t = config_.output_terms[k];
      const double wk = wa[n];
      if (xm <= t.a || xm >= t.c) continue;
      if (xm < t.a + wk * (t.b - t.a)) {  // rising edge (b > a here)
        const double inv = inv_rise_[k];
        v0[n_l] = (x0 - t.a) * inv;
        v1[n_l] = (x1 - t.a) * inv;
      } else if (xm <= t.c - wk * (t.c - t.b)) {  // clipped plateau
        v0[n_l] = wk;
        v1[n_l] = wk;
      } else {  // falling edge (c > b here)
        const double inv = inv_fall_[k];
        v0[n_l] = (t.c - x0) * inv;
        v1[n_l] = (t.c - x1) * inv;
      }
      ++n_l;
    }
    if (n_l == 0) continue;
    if (n_l == 1) {
      integrateLinear(x0, x1, v0[0], v1[0], area, moment);
      continue;
    }
    // Crossings, as fractions t of the interval (values are linear in t).
    int n_t = 0;
    ts[n_t++] = 0.0;
    ts[n_t++] = 1.0;
    for (int p = 0; p < n_l; ++p) {
      for (int q = p + 1; q < n_l; ++q) {
        const double d0 = v0[p] - v0[q];
        const double d1 = v1[p] - v1[q];
        if ((d0 < 0.0 && d1 > 0.0) || (d0 > 0.0 && d1 < 0.0)) ts[n_t++] = d0 / (d0 - d1);
      }
    }
    if (n_t > 2) sortSmall(ts.data(), n_t);
    const double h = x1 - x0;
    double t_prev = 0.0;
    double m_prev = 0.0;
    for (int n = 0; n < n_l; ++n) m_prev = std::max(m_prev, v0[n]);
    for (int n = 1; n < n_t; ++n) {
      const double tn = ts[n];
      double m = 0.0;
      for (int l = 0; l < n_l; ++l) m = std::max(m, v0[l] + tn * (v1[l] - v0[l]));
      if (tn > t_prev) integrateLinear(x0 + t_prev * h, x0 + tn * h, m_prev, m, area, moment);
      t_prev = tn;
      m_prev = m;
    }
  }
  if (!(area > 0.0)) return 0.0;
  // Rounding could put the ratio a hair outside the range it is an average over.
  return std::min(hi, std::max(lo, moment / area));
}

double MamdaniEngine::evaluate(double e, double edot) const {
  if (std::isnan(e) || std::isnan(edot)) return std::numeric_limits<double>::quiet_NaN();
  return centroid(strengths(e, edot));
}

FuzzyCompensator::FuzzyCompensator(const CompensatorConfig& config)
    : config_(validated(config)), engine_(config_.engine) {}

void FuzzyCompensator::compute(const Vec4& e, const Vec4& edot, const Vec4& delta_est, Vec4& rho,
                               Vec4& u_fuzzy) const {
  for (int i = 0; i < 4; ++i) {
    rho(i) = engine_.evaluate(e(i) / config_.e_range(i), edot(i) / config_.edot_range(i));
    switch (config_.scale_mode) {
      case ScaleMode::kEstimateMagnitude:
        u_fuzzy(i) = rho(i) * std::abs(delta_est(i));
        break;
      case ScaleMode::kEstimate:
        u_fuzzy(i) = rho(i) * delta_est(i);
        break;
      case ScaleMode::kFixed:
        u_fuzzy(i) = rho(i) * config_.gain(i);
        break;
    }
  }
}

}  // namespace uvms::fuzzy
