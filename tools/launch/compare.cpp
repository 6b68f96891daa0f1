#include "compare.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace uvms::launch {

using nlohmann::json;

namespace {

struct Signal {
  const char* name;
  const plant::Vec4 sim::Sample::*vec;
};
constexpr Signal kSignals[] = {
    {"q", &sim::Sample::q},           {"qd", &sim::Sample::qd},
    {"ref", &sim::Sample::q_d},       {"refd", &sim::Sample::qd_d},
    {"tau", &sim::Sample::tau},       {"tau_mpc", &sim::Sample::tau_mpc},
    {"dest", &sim::Sample::delta_est}, {"rho", &sim::Sample::rho},
    {"ufz", &sim::Sample::u_fuzzy},   {"dist", &sim::Sample::disturbance},
    {"taua", &sim::Sample::tau_applied}};
constexpr const char* kAxes[] = {"x", "z", "pitch", "link"};

double absDiff(double a, double b) {
  if (a == b) return 0.0;  // also equal infinities
  const double d = std::fabs(a - b);
  return std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
}

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

json compareRuns(const std::vector<sim::Sample>& a, const std::vector<sim::Sample>& b) {
  json signals = json::object();
  double overall = 0.0;
  long mode_mismatches = 0, step_mismatches = 0;
  const std::size_t n = std::min(a.size(), b.size());
  auto put = [&](const std::string& name, double v) {
    const double old = signals.contains(name) ? signals[name].get<double>() : 0.0;
    signals[name] = std::max(old, v);
    overall = std::max(overall, v);
  };
  double t_diff = 0.0, w_diff = 0.0;
  std::vector<double> diffs(std::size(kSignals) * 4, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    if (a[k].step != b[k].step) ++step_mismatches;
    if (a[k].mode != b[k].mode) ++mode_mismatches;
    t_diff = std::max(t_diff, absDiff(a[k].t, b[k].t));
    w_diff = std::max(w_diff, absDiff(a[k].weight, b[k].weight));
    for (std::size_t s = 0; s < std::size(kSignals); ++s)
      for (int i = 0; i < 4; ++i)
        diffs[s * 4 + static_cast<std::size_t>(i)] =
            std::max(diffs[s * 4 + static_cast<std::size_t>(i)],
                     absDiff((a[k].*kSignals[s].vec)(i), (b[k].*kSignals[s].vec)(i)));
  }
  signals["t"] = 0.0;
  put("t", t_diff);
  put("weight", w_diff);
  for (std::size_t s = 0; s < std::size(kSignals); ++s)
    for (std::size_t i = 0; i < 4; ++i)
      put(std::string(kSignals[s].name) + "_" + kAxes[i], diffs[s * 4 + i]);
  bool inf = false;
  for (auto& [k, v] : signals.items())
    if (!std::isfinite(v.get<double>())) {
      v = nullptr;
      inf = true;
    }
  if (a.size() != b.size() || step_mismatches > 0) inf = true;
  return {{"max_abs_diff", inf ? json(nullptr) : json(overall)},
          {"rows", {a.size(), b.size()}},
          {"step_mismatches", step_mismatches},
          {"mode_mismatches", mode_mismatches},
          {"signals", signals}};
}

double maxAbsDiff(const json& comparison) {
  const json& v = comparison.at("max_abs_diff");
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::infinity();
}

json switchTransient(const std::vector<sim::Sample>& rows, double dt, double blend_time) {
  long switch_index = -1;
  for (std::size_t k = 1; k < rows.size(); ++k)
    if (rows[k].mode == sim::Mode::kRmpf && rows[k - 1].mode == sim::Mode::kMpc) {
      switch_index = static_cast<long>(k);
      break;
    }
  const long blend = std::lround(blend_time / dt);
  double in_max = 0.0, out_max = 0.0;
  long in_step = -1, out_step = -1;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const double d = (rows[k].tau - rows[k - 1].tau).cwiseAbs().maxCoeff();
    const long step = rows[k].step;
    const bool inside = switch_index >= 0 && static_cast<long>(k) >= switch_index &&
                        static_cast<long>(k) <= switch_index + blend;
    if (inside && d > in_max) {
      in_max = d;
      in_step = step;
    }
    if (!inside && d > out_max) {
      out_max = d;
      out_step = step;
    }
  }
  const long switch_step = switch_index >= 0 ? rows[static_cast<std::size_t>(switch_index)].step : -1;
  return {{"switch_step", switch_step},
          {"switch_time", switch_step >= 0 ? json(static_cast<double>(switch_step) * dt) : json(nullptr)},
          {"blend_steps", blend},
          {"max_dtau_in_blend", number(in_max)},
          {"max_dtau_in_blend_step", in_step},
          {"max_dtau_outside", number(out_max)},
          {"max_dtau_outside_step", out_step}};
}

}  // namespace uvms::launch
