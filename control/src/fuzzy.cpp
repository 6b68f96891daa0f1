#include <uvms/control/fuzzy.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace uvms::fuzzy {

namespace {

double clampUnit(double x) { return std::min(1.0, std::max(-1.0, x)); }

// Exact integrals of a linear function going from m0 at x0 to m1 at x1: area and first moment.
void integrateLinear(double x0, double x1, double m0, double m1, double& area, double& moment) {
  const double h = x1 - x0;
  area += 0.5 * h * (m0 + m1);
  moment += h / 6.0 * (x0 * (2.0 * m0 + m1) + x1 * (m0 + 2.0 * m1));
}

// The same for the segment from (x0, m0) to (x1, m1) with slope `slope`, restricted to
// [lo, hi] (the centroid's range); empty or reversed segments add nothing.
inline void addSegment(double x0, double x1, double m0, double m1, double slope, double lo,
                       double hi, double& area, double& moment) {
  if (!(x1 > x0)) return;
  if (x0 < lo || x1 > hi) {
    if (!(x1 > lo) || !(x0 < hi)) return;
    if (x0 < lo) {
      m0 += slope * (lo - x0);
      x0 = lo;
    }
    if (x1 > hi) {
      m1 -= slope * (x1 - hi);
      x1 = hi;
    }
  }
  integrateLinear(x0, x1, m0, m1, area, moment);
}

// Area and first moment of the trapezoid (a, 0), (r, h), (f, h), (c, 0), a <= r <= f <= c:
// the three segments' integrals summed and simplified.
inline void addTrapezoid(double a, double r, double f, double c, double h, double& area,
                         double& moment) {
  area += 0.5 * h * ((c - a) + (f - r));
  moment += h / 6.0 * ((c * c + c * f + f * f) - (a * a + a * r + r * r));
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

MamdaniEngine::MamdaniEngine(const EngineConfig& config)
    : config_(validated(config)),
      e_cells_(indexCells(config_.e_terms)),
      edot_cells_(indexCells(config_.edot_terms)) {
  const TermSet& out = config_.output_terms;
  for (int k = 0; k < kTerms; ++k) {
    const Triangle& t = out[k];
    inv_rise_[k] = t.b > t.a ? 1.0 / (t.b - t.a) : 0.0;
    inv_fall_[k] = t.c > t.b ? 1.0 / (t.c - t.b) : 0.0;
    out_order_[k] = k;
    out_inside_[k] = t.a >= config_.output_min && t.c <= config_.output_max;
  }
  std::stable_sort(out_order_.begin(), out_order_.end(), [&out](int p, int q) {
    return out[p].a < out[q].a || (out[p].a == out[q].a && out[p].c < out[q].c);
  });
  for (int o = 0; o < kTerms; ++o) out_rank_[out_order_[o]] = o;
  // For p before q: disjoint open supports, or a simple overlap (p only falling, q only
  // rising on it). The uniform grid has only these.
  std::array<std::array<bool, kTerms>, kTerms> disjoint{};
  std::array<std::array<bool, kTerms>, kTerms> simple{};
  for (int p = 0; p < kTerms; ++p) {
    for (int q = 0; q < kTerms; ++q) {
      if (out_rank_[p] >= out_rank_[q]) continue;
      const Triangle& tp = out[p];
      const Triangle& tq = out[q];
      disjoint[p][q] = tp.c <= tq.a;
      simple[p][q] = !disjoint[p][q] && tp.b <= tq.a && tp.c <= tq.b;
      if (simple[p][q]) {
        // Both slopes are finite here: c_p > a_q forces c_p > b_p and b_q > a_q.
        const double sf = inv_fall_[p];
        const double sr = inv_rise_[q];
        PairOverlap& po = overlap_[p][q];
        po.overlaps = true;
        po.inside = tq.a >= config_.output_min && tp.c <= config_.output_max;
        po.peak_x = (tp.c * sf + tq.a * sr) / (sf + sr);
        po.peak_mu = std::min(1.0, std::max(0.0, (po.peak_x - tq.a) * sr));
      }
    }
  }
  for (unsigned mask = 0; mask < closed_form_.size(); ++mask) {
    std::array<int, kTerms> act{};
    int n = 0;
    for (int o = 0; o < kTerms; ++o) {
      if (mask & (1u << o)) act[n++] = out_order_[o];
    }
    bool ok = true;
    for (int i = 0; i < n && ok; ++i) {
      for (int j = i + 1; j < n && ok; ++j) {
        ok = disjoint[act[i]][act[j]] || (j == i + 1 && simple[act[i]][act[j]]);
      }
    }
    closed_form_[mask] = ok ? 1 : 0;
  }
}

MamdaniEngine::InputCells MamdaniEngine::indexCells(const TermSet& set) {
  InputCells cells;
  cells.ends.fill(std::numeric_limits<double>::infinity());
  int n = 0;
  for (const Triangle& t : set) {
    cells.ends[n++] = t.a;
    cells.ends[n++] = t.c;
  }
  std::sort(cells.ends.begin(), cells.ends.begin() + n);
  n = static_cast<int>(std::unique(cells.ends.begin(), cells.ends.begin() + n) -
                       cells.ends.begin());
  std::fill(cells.ends.begin() + n, cells.ends.end(), std::numeric_limits<double>::infinity());
  // Strictly inside the open cell (ends[i-1], ends[i]) a term is > 0 exactly when its open
  // support (a, c) covers the cell: a and c are themselves ends, so a <= ends[i-1] and
  // c >= ends[i]. The outer cells (i == 0, i == n) lie outside every support.
  for (int i = 1; i < n; ++i) {
    int m = 0;
    for (int k = 0; k < kTerms; ++k) {
      if (set[k].a <= cells.ends[i - 1] && set[k].c >= cells.ends[i]) {
        cells.terms[i][m++] = static_cast<signed char>(k);
      }
    }
    cells.count[i] = static_cast<signed char>(m);
  }
  return cells;
}

int MamdaniEngine::firing(const TermSet& set, const InputCells& cells, double x, int* idx,
                          double* mu) {
  // Cell of x = number of ends below it (branch-free binary search over the padded ends).
  int cell = 0;
  for (int step = InputCells::kSlots / 2; step > 0; step /= 2) {
    cell += cells.ends[cell + step - 1] < x ? step : 0;
  }
  int n = 0;
  if (cells.ends[cell] == x) {
    // On an end (a foot, the peak of a vertical edge, a clamped input at +-1 on the uniform
    // grid) the open-cell lists do not apply: test every term.
    for (int k = 0; k < kTerms; ++k) {
      const double m = set[k](x);
      if (m > 0.0) {
        idx[n] = k;
        mu[n++] = m;
      }
    }
    return n;
  }
  const int count = cells.count[cell];
  for (int c = 0; c < count; ++c) {
    const int k = cells.terms[cell][c];
    const double m = set[k](x);  // the same formula as the plain scan: identical memberships
    if (m > 0.0) {
      idx[n] = k;
      mu[n++] = m;
    }
  }
  return n;
}

unsigned MamdaniEngine::fire(double e, double edot, Strengths& w) const {
  std::array<int, kTerms> idx_e;
  std::array<double, kTerms> mu_e;
  std::array<int, kTerms> idx_d;
  std::array<double, kTerms> mu_d;
  const int n_e = firing(config_.e_terms, e_cells_, clampUnit(e), idx_e.data(), mu_e.data());
  const int n_d =
      firing(config_.edot_terms, edot_cells_, clampUnit(edot), idx_d.data(), mu_d.data());
  unsigned mask = 0;
  for (int i = 0; i < n_d; ++i) {
    const auto& row = config_.rules[idx_d[i]];
    for (int j = 0; j < n_e; ++j) {
      const int k = row[idx_e[j]];
      w[k] = std::max(w[k], std::min(mu_d[i], mu_e[j]));
      mask |= 1u << out_rank_[k];
    }
  }
  return mask;
}

Strengths MamdaniEngine::strengths(double e, double edot) const {
  Strengths w{};
  if (std::isnan(e) || std::isnan(edot)) return w;
  fire(e, edot, w);
  return w;
}

double MamdaniEngine::evaluate(double e, double edot) const {
  if (std::isnan(e) || std::isnan(edot)) return std::numeric_limits<double>::quiet_NaN();
  Strengths w{};
  const unsigned mask = fire(e, edot, w);
  return centroidOf(w, mask);
}

double MamdaniEngine::centroid(const Strengths& w) const {
  unsigned mask = 0;
  for (int k = 0; k < kTerms; ++k) mask |= (w[k] > 0.0 ? 1u : 0u) << out_rank_[k];
  return centroidOf(w, mask);
}

double MamdaniEngine::centroidOf(const Strengths& w, unsigned order_mask) const {
  if (order_mask == 0) return 0.0;
  if (!closed_form_[order_mask]) return sweepCentroid(w);
  // No point lies under three active supports and neighbours overlap simply, so
  // max_k min(w_k, T_k) = sum_k min(w_k, T_k) - sum_neighbours min(w_p, w_q, T_p, T_q):
  // trapezoids minus clipped overlap triangles, each integrated in closed form.
  const double lo = config_.output_min;
  const double hi = config_.output_max;
  double area = 0.0;
  double moment = 0.0;
  int prev = -1;
  double w_prev = 0.0;
  for (unsigned m = order_mask; m != 0; m &= m - 1) {
    const int k = out_order_[__builtin_ctz(m)];
    const double wk = std::min(w[k], 1.0);
    const Triangle& t = config_.output_terms[k];
    const double rise_end = t.a + wk * (t.b - t.a);
    const double fall_start = t.c - wk * (t.c - t.b);
    if (out_inside_[k]) {
      addTrapezoid(t.a, rise_end, fall_start, t.c, wk, area, moment);
    } else {
      addSegment(t.a, rise_end, 0.0, wk, inv_rise_[k], lo, hi, area, moment);
      addSegment(rise_end, fall_start, wk, wk, 0.0, lo, hi, area, moment);
      addSegment(fall_start, t.c, wk, 0.0, -inv_fall_[k], lo, hi, area, moment);
    }
    if (prev >= 0 && overlap_[prev][k].overlaps) {
      const PairOverlap& po = overlap_[prev][k];
      const Triangle& tp = config_.output_terms[prev];
      const double wm = std::min(w_prev, wk);
      // The overlap minimum: the triangle (a_q, 0), peak, (c_p, 0), cut at wm if lower.
      const bool cut = wm < po.peak_mu;
      const double top = cut ? wm : po.peak_mu;
      const double x_up = cut ? t.a + wm * (t.b - t.a) : po.peak_x;
      const double x_down = cut ? tp.c - wm * (tp.c - tp.b) : po.peak_x;
      double a2 = 0.0;
      double m2 = 0.0;
      if (po.inside) {
        addTrapezoid(t.a, x_up, x_down, tp.c, top, a2, m2);
      } else {
        addSegment(t.a, x_up, 0.0, top, inv_rise_[k], lo, hi, a2, m2);
        addSegment(x_up, x_down, top, top, 0.0, lo, hi, a2, m2);
        addSegment(x_down, tp.c, top, 0.0, -inv_fall_[prev], lo, hi, a2, m2);
      }
      area -= a2;
      moment -= m2;
    }
    prev = k;
    w_prev = wk;
  }
  if (!(area > 0.0)) return 0.0;
  // Rounding could put the ratio a hair outside the range it is an average over.
  return std::min(hi, std::max(lo, moment / area));
}

namespace {

// One linear piece of a clipped term: value q + s (x - p).
struct Line {
  double s;
  double p;
  double q;
  double at(double x) const { return q + s * (x - p); }
};

}  // namespace

// Any triangles: sweep the breakpoints, integrating the upper envelope interval by interval.
double MamdaniEngine::sweepCentroid(const Strengths& w) const {
  const double lo = config_.output_min;
  const double hi = config_.output_max;
  // Each active clipped triangle contributes four events: at a it starts rising, where the
  // rise reaches w its plateau starts, where the fall leaves w it starts falling, at c it
  // ends. Tag = 4 * slot + kind. Inserted in sorted position as they come (stable, so one
  // term's own events keep their order even when some coincide).
  constexpr int kMaxEvents = 4 * kTerms;
  std::array<double, kMaxEvents> ex{};
  std::array<int, kMaxEvents> tag{};
  int n_ev = 0;
  auto insert = [&](double x, int t) {
    int j = n_ev++;
    while (j > 0 && ex[j - 1] > x) {
      ex[j] = ex[j - 1];
      tag[j] = tag[j - 1];
      --j;
    }
    ex[j] = x;
    tag[j] = t;
  };
  // pieces[slot][kind]: the line that starts at event `kind` (rising, plateau, falling).
  std::array<std::array<Line, 3>, kTerms> pieces{};
  int n_act = 0;
  for (int o = 0; o < kTerms; ++o) {
    const int k = out_order_[o];
    const double wk = std::min(w[k], 1.0);
    if (!(wk > 0.0)) continue;
    const Triangle& t = config_.output_terms[k];
    const double rise_end = t.a + wk * (t.b - t.a);
    // Rounding must not put the fall before the rise when wk == 1.
    const double fall_start = std::max(rise_end, t.c - wk * (t.c - t.b));
    pieces[n_act] = {Line{inv_rise_[k], t.a, 0.0}, Line{0.0, 0.0, wk},
                     Line{-inv_fall_[k], t.c, 0.0}};
    const int base = 4 * n_act++;
    insert(t.a, base);
    insert(rise_end, base + 1);
    insert(fall_start, base + 2);
    insert(t.c, base + 3);
  }
  if (n_act == 0) return 0.0;

  double area = 0.0;
  double moment = 0.0;
  // state[slot]: 0 off, else 1 + index into pieces[slot].
  std::array<int, kTerms> state{};
  std::array<Line, kTerms> live{};
  std::array<double, kTerms> v0{};
  std::array<double, kTerms> v1{};
  for (int s = 0; s + 1 < n_ev; ++s) {
    state[tag[s] >> 2] = (tag[s] + 1) & 3;
    if (ex[s] >= hi) break;
    const double x0 = std::max(ex[s], lo);
    const double x1 = std::min(ex[s + 1], hi);
    if (!(x1 > x0)) continue;
    // Between two events every live term is one line; the aggregated set is their upper
    // envelope, convex on the interval.
    int n_l = 0;
    for (int m = 0; m < n_act; ++m) {
      if (state[m] != 0) live[n_l++] = pieces[m][state[m] - 1];
    }
    if (n_l == 0) continue;
    if (n_l == 1) {
      integrateLinear(x0, x1, live[0].at(x0), live[0].at(x1), area, moment);
      continue;
    }
    // Walk the envelope (values linear in the fraction t of the interval): from the top line
    // at t = 0, move to the line that overtakes it first; each switch raises the slope, so
    // at most n_l - 1 switches.
    int cur = 0;
    for (int l = 0; l < n_l; ++l) {
      v0[l] = live[l].at(x0);
      v1[l] = live[l].at(x1);
      if (v0[l] > v0[cur] || (v0[l] == v0[cur] && v1[l] > v1[cur])) cur = l;
    }
    const double h = x1 - x0;
    double t_prev = 0.0;
    double m_prev = v0[cur];
    for (;;) {
      int next = -1;
      double t_next = 1.0;
      for (int l = 0; l < n_l; ++l) {
        const double d0 = v0[l] - v0[cur];
        const double d1 = v1[l] - v1[cur];
        if (!(d1 > 0.0) || !(d1 > d0)) continue;
        const double tc = std::max(t_prev, d0 / (d0 - d1));
        if (next < 0 || tc < t_next || (tc == t_next && v1[l] > v1[next])) {
          next = l;
          t_next = tc;
        }
      }
      if (next < 0 || !(t_next < 1.0)) {
        double m_end = 0.0;
        for (int l = 0; l < n_l; ++l) m_end = std::max(m_end, v1[l]);
        integrateLinear(x0 + t_prev * h, x1, m_prev, m_end, area, moment);
        break;
      }
      double m = 0.0;
      for (int l = 0; l < n_l; ++l) m = std::max(m, v0[l] + t_next * (v1[l] - v0[l]));
      if (t_next > t_prev) {
        integrateLinear(x0 + t_prev * h, x0 + t_next * h, m_prev, m, area, moment);
      }
      t_prev = t_next;
      m_prev = m;
      cur = next;
    }
  }
  if (!(area > 0.0)) return 0.0;
  return std::min(hi, std::max(lo, moment / area));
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
