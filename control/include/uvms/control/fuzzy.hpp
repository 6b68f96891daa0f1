#pragma once
/// @file Two-input Mamdani fuzzy engine and the per-axis fuzzy compensator (paper
/// eqs. 42-45, Table 2, Fig. 3).
#include <array>
#include <uvms/control/types.hpp>

namespace uvms::fuzzy {

using control::Vec4;

inline constexpr int kTerms = 7;
enum Term : int { kNB = 0, kNM, kNS, kZE, kPS, kPM, kPB };
inline constexpr const char* kTermNames[kTerms] = {"NB", "NM", "NS", "ZE", "PS", "PM", "PB"};

/// Triangular membership function: 0 at a and c, 1 at b (a <= b <= c; a == b or b == c
/// gives a vertical edge).
struct Triangle {
  double a;
  double b;
  double c;
  double operator()(double x) const;
};

using TermSet = std::array<Triangle, kTerms>;
/// rules[i][j]: output term for (edot term i, e term j) - Table 2's rows are edot, columns e.
using RuleTable = std::array<std::array<int, kTerms>, kTerms>;
/// Firing strength per output term (index = Term), each in [0, 1].
using Strengths = std::array<double, kTerms>;

struct EngineConfig {
  TermSet e_terms;       ///< input 1 (scaled error), universe [-1, 1]
  TermSet edot_terms;    ///< input 2 (scaled error rate), universe [-1, 1]
  TermSet output_terms;  ///< rho
  double output_min = -1.0;  ///< centroid integration range of rho
  double output_max = 1.0;
  RuleTable rules;
  /// Seven evenly spaced triangles on [-1, 1] (peaks at k/3), neighbours crossing at 0.5,
  /// the outer ones extending past the universe: our reading of Fig. 3.
  static TermSet uniformTerms();
  /// Table 2 exactly as printed in the paper.
  static RuleTable paperRules();
  static EngineConfig paperDefault();
};

/// Mamdani inference: min conjunction, min implication, max aggregation, centre of gravity
/// over [output_min, output_max]. The centroid is computed exactly (the aggregated set is
/// piecewise linear), not by sampling. Allocates nothing.
class MamdaniEngine {
 public:
  /// Throws std::invalid_argument on malformed terms, range or rule indices.
  explicit MamdaniEngine(const EngineConfig& config);
  const EngineConfig& config() const { return config_; }
  /// e, edot: scaled inputs, clamped to [-1, 1] (a NaN input gives NaN). Returns rho in
  /// [output_min, output_max]; 0 when no rule fires.
  double evaluate(double e, double edot) const;
  /// Rule firing: strength of each output term, max over its rules of min(mu_e, mu_edot).
  /// Inputs clamped as in evaluate(); a NaN input gives all zero.
  Strengths strengths(double e, double edot) const;
  /// Exact centre of gravity over [output_min, output_max] of max_k min(w_k, T_k(y)).
  /// w: size kTerms, each in [0, 1]. Returns 0 when the aggregated set has no area.
  double centroid(const Strengths& w) const;

 private:
  // Where an input's terms fire: the distinct support ends (every a and c) of its terms,
  // sorted, cut the line into open cells; inside a cell the set of terms with membership > 0
  // is fixed, so evaluation looks the cell up instead of testing all seven terms.
  struct InputCells {
    static constexpr int kSlots = 16;  // >= 2 kTerms, a power of two for the binary search
    std::array<double, kSlots> ends{};  ///< sorted, distinct; unused slots +inf
    /// terms[i]: indices of the terms > 0 on the cell left of ends[i] (i == n_ends: right of all)
    std::array<std::array<signed char, kTerms>, kSlots> terms{};
    std::array<signed char, kSlots> count{};
  };
  static InputCells indexCells(const TermSet& set);
  // Terms of `set` with membership > 0 at x (clamped, not NaN): indices into idx, memberships
  // into mu (both size kTerms). Returns how many.
  static int firing(const TermSet& set, const InputCells& cells, double x, int* idx, double* mu);
  // strengths() for inputs known not NaN, also returning which output terms fired as a mask
  // over out_order_ (bit o = term out_order_[o]).
  unsigned fire(double e, double edot, Strengths& w) const;
  // centroid() given that mask.
  double centroidOf(const Strengths& w, unsigned order_mask) const;
  double sweepCentroid(const Strengths& w) const;

  EngineConfig config_;
  InputCells e_cells_;
  InputCells edot_cells_;
  // 1 / (b - a) and 1 / (c - b) of each output term (0 for a vertical edge), so the
  // centroid's inner loop never divides.
  std::array<double, kTerms> inv_rise_{};
  std::array<double, kTerms> inv_fall_{};
  // Output terms by increasing a (then c): their breakpoints then arrive nearly sorted.
  std::array<int, kTerms> out_order_{};
  std::array<int, kTerms> out_rank_{};  ///< inverse of out_order_
  std::array<bool, kTerms> out_inside_{};  ///< support within [output_min, output_max]
  // Closed-form centroid (see centroid()): for output terms p before q in out_order_ whose
  // open supports overlap with p only falling and q only rising there, min(T_p, T_q) is the
  // triangle (a_q, 0), (peak_x, peak_mu), (c_p, 0).
  struct PairOverlap {
    bool overlaps = false;
    bool inside = false;  ///< the overlap lies within [output_min, output_max]
    double peak_x = 0.0;
    double peak_mu = 0.0;
  };
  std::array<std::array<PairOverlap, kTerms>, kTerms> overlap_{};
  // closed_form_[mask] (bit o = output term out_order_[o] active): 1 when that set of terms has only
  // such simple pairwise overlaps (consecutive in out_order_) and no point inside three
  // supports, so max = sum of terms - sum of neighbour minima exactly.
  std::array<unsigned char, 1 << kTerms> closed_form_{};
};

/// How rho turns into a generalised force (docs/control.md discusses the choice).
enum class ScaleMode {
  kEstimateMagnitude,  ///< u_fuzzy_i = rho_i |delta_est_i| (default)
  kEstimate,           ///< u_fuzzy_i = rho_i delta_est_i (eq. 44 read literally)
  kFixed,              ///< u_fuzzy_i = rho_i gain_i
};

/// What the engine's inputs e and edot are.
enum class FuzzyInput {
  kError,              ///< the tracking error e = q - q_d and its rate (the paper's reading)
  kPerturbationError,  ///< the part of it the perturbation causes: the estimator's z
};

struct CompensatorConfig {
  EngineConfig engine = EngineConfig::paperDefault();
  FuzzyInput input = FuzzyInput::kError;
  /// Input scaling: engine input = e_i / e_range_i, size 4 [m, m, rad, rad], > 0.
  Vec4 e_range = Vec4::Constant(0.5);
  /// engine input = edot_i / edot_range_i, size 4 [m/s, m/s, rad/s, rad/s], > 0.
  Vec4 edot_range = Vec4::Constant(1.0);
  ScaleMode scale_mode = ScaleMode::kEstimateMagnitude;
  /// Used with ScaleMode::kFixed: size 4 [N, N, N m, N m].
  Vec4 gain = Vec4::Zero();
};

/// One engine per axis (same rules, per-axis scaling).
class FuzzyCompensator {
 public:
  explicit FuzzyCompensator(const CompensatorConfig& config);
  const CompensatorConfig& config() const { return config_; }
  /// e = q - q_d, edot = qd - qd_d, delta_est: size 4. Writes rho (dimensionless) and
  /// u_fuzzy [N, N, N m, N m]. Allocates nothing.
  void compute(const Vec4& e, const Vec4& edot, const Vec4& delta_est, Vec4& rho,
               Vec4& u_fuzzy) const;

 private:
  CompensatorConfig config_;
  MamdaniEngine engine_;
};

}  // namespace uvms::fuzzy
