#pragma once
// Shared by the fuzzy tests: independent reference implementations and configurations.
#include <algorithm>
#include <cmath>
#include <random>
#include <uvms/control/fuzzy.hpp>
#include <vector>

namespace uvms::fuzzy::test {

/// Input pairs (e, edot) on the scaled universe: random points, every pair of term peaks,
/// and points outside [-1, 1] (which the engine clamps). Fixed seed.
inline std::vector<std::pair<double, double>> samplePairs(int n_random, unsigned seed) {
  std::vector<std::pair<double, double>> out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> in(-1.0, 1.0);
  std::uniform_real_distribution<double> wide(-3.0, 3.0);
  for (int i = 0; i < n_random; ++i) {
    // One in eight draws from the wider interval to exercise the clamping.
    if (i % 8 == 7) {
      out.emplace_back(wide(rng), wide(rng));
    } else {
      out.emplace_back(in(rng), in(rng));
    }
  }
  for (int i = -3; i <= 3; ++i) {
    for (int j = -3; j <= 3; ++j) out.emplace_back(i / 3.0, j / 3.0);
  }
  return out;
}

/// Deliberately irregular terms: uneven spacing, asymmetric sides, overlaps of more than two
/// neighbours; with vertical_edges three of them have a == b or b == c.
inline TermSet irregularTerms(bool vertical_edges) {
  const double v = vertical_edges ? 1.0 : 0.0;  // 1 collapses one side of three terms
  return TermSet{{
      {-1.5, -1.0, -0.6},
      {-1.0, -0.7, -0.2},
      {-0.8 - 0.25 * (1.0 - v), -0.8, -0.1},  // a == b with vertical_edges
      {-0.3, 0.05, 0.3},
      {0.0, 0.4, 0.4 + 0.3 * (1.0 - v)},  // b == c with vertical_edges
      {0.2, 0.55, 1.1},
      {0.95 - 0.45 * (1.0 - v), 0.95, 1.7},  // a == b with vertical_edges
  }};
}

/// A rule table unrelated to Table 2, drawn at random (fixed seed).
inline RuleTable randomRules(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> term(0, kTerms - 1);
  RuleTable r{};
  for (auto& row : r) {
    for (auto& x : row) x = term(rng);
  }
  return r;
}

inline EngineConfig irregularConfig(bool vertical_edges) {
  EngineConfig c;
  c.e_terms = irregularTerms(vertical_edges);
  c.edot_terms = EngineConfig::uniformTerms();
  // Asymmetric edot terms too: stretch the uniform ones more on the positive side.
  for (auto& t : c.edot_terms) {
    for (double* x : {&t.a, &t.b, &t.c}) *x = *x >= 0.0 ? 1.3 * *x : 0.8 * *x;
  }
  c.output_terms = irregularTerms(vertical_edges);
  c.output_min = -1.2;
  c.output_max = 1.4;
  c.rules = randomRules(7u);
  return c;
}

/// Firing strengths computed the plain way: all 49 rules, no shortcuts.
inline Strengths referenceStrengths(const EngineConfig& c, double e, double edot) {
  e = std::clamp(e, -1.0, 1.0);
  edot = std::clamp(edot, -1.0, 1.0);
  Strengths w{};
  for (int i = 0; i < kTerms; ++i) {
    for (int j = 0; j < kTerms; ++j) {
      const double s = std::min(c.edot_terms[i](edot), c.e_terms[j](e));
      w[c.rules[i][j]] = std::max(w[c.rules[i][j]], s);
    }
  }
  return w;
}

/// Brute-force centre of gravity: midpoint rule with about n cells over the output range.
/// The range is first cut at the vertical edges of the output terms (the only places where
/// the aggregated set jumps), so each cell sees a continuous function and the rule's error is
/// O(dx^2) rather than O(dx). Nothing else of the set's structure is used.
struct Cog {
  double area;      ///< integral of the aggregated set over the output range
  double centroid;  ///< 0 when area is 0
};

inline Cog bruteCog(const EngineConfig& c, const Strengths& w, int n) {
  const double lo = c.output_min;
  const double hi = c.output_max;
  std::vector<double> cuts{lo, hi};
  for (const Triangle& t : c.output_terms) {
    if (t.a == t.b && t.a > lo && t.a < hi) cuts.push_back(t.a);
    if (t.b == t.c && t.c > lo && t.c < hi) cuts.push_back(t.c);
  }
  std::sort(cuts.begin(), cuts.end());
  double area = 0.0;
  double moment = 0.0;
  for (std::size_t s = 0; s + 1 < cuts.size(); ++s) {
    const double len = cuts[s + 1] - cuts[s];
    if (!(len > 0.0)) continue;
    const int cells = std::max(1, static_cast<int>(n * len / (hi - lo)));
    const double dx = len / cells;
    for (int i = 0; i < cells; ++i) {
      const double y = cuts[s] + (i + 0.5) * dx;
      double mu = 0.0;
      for (int k = 0; k < kTerms; ++k) {
        if (w[k] > 0.0) mu = std::max(mu, std::min(w[k], c.output_terms[k](y)));
      }
      area += mu * dx;
      moment += mu * y * dx;
    }
  }
  return Cog{area, area > 0.0 ? moment / area : 0.0};
}

inline double bruteCentroid(const EngineConfig& c, const Strengths& w, int n) {
  return bruteCog(c, w, n).centroid;
}

}  // namespace uvms::fuzzy::test
