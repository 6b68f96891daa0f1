#include <uvms/app/io.hpp>

#include <uvms/sim/estimator_choice.hpp>

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace uvms::io {

namespace fs = std::filesystem;

namespace {
constexpr const char* kGroups[] = {"q", "qd", "ref", "refd", "tau", "tau_mpc",
                                   "dest", "rho", "ufz", "dist", "taua"};
constexpr int kGroupCount = 11;
constexpr int kColumns = 4 + kGroupCount * plant::kDof + 1;  // + held

std::string errnoText() { return std::strerror(errno); }

const Vec4* groupsOf(const sim::Sample& s, int g) {
  switch (g) {
    case 0: return &s.q;
    case 1: return &s.qd;
    case 2: return &s.q_d;
    case 3: return &s.qd_d;
    case 4: return &s.tau;
    case 5: return &s.tau_mpc;
    case 6: return &s.delta_est;
    case 7: return &s.rho;
    case 8: return &s.u_fuzzy;
    case 9: return &s.disturbance;
    default: return &s.tau_applied;
  }
}
Vec4* groupsOf(sim::Sample& s, int g) {
  return const_cast<Vec4*>(groupsOf(static_cast<const sim::Sample&>(s), g));
}
}  // namespace

std::string csvHeader() {
  std::string h = "step,t,mode,weight";
  for (const char* g : kGroups)
    for (const char* axis : plant::kAxisNames) h += std::string(",") + g + "_" + axis;
  return h + ",held";
}

CsvWriter::CsvWriter(std::string path)
    : path_(std::move(path)), tmp_path_(path_ + ".tmp"), buffer_(1 << 20) {
  file_ = std::fopen(tmp_path_.c_str(), "wb");
  if (!file_) throw std::runtime_error(tmp_path_ + ": cannot create: " + errnoText());
  std::setvbuf(file_, buffer_.data(), _IOFBF, buffer_.size());
  const std::string header = csvHeader() + "\n";
  ok_ = std::fputs(header.c_str(), file_) >= 0;
}

CsvWriter::~CsvWriter() {
  if (file_) {
    std::fclose(file_);
    std::remove(tmp_path_.c_str());
  }
}

void CsvWriter::consume(const sim::Sample& s) {
  int n = std::fprintf(file_, "%ld,%.17g,%s,%.17g", s.step, s.t, sim::modeName(s.mode), s.weight);
  for (int g = 0; g < kGroupCount && n >= 0; ++g) {
    const Vec4& v = *groupsOf(s, g);
    n = std::fprintf(file_, ",%.17g,%.17g,%.17g,%.17g", v[0], v[1], v[2], v[3]);
  }
  if (n >= 0) n = std::fprintf(file_, ",%d", s.held ? 1 : 0);
  if (n < 0 || std::fputc('\n', file_) == EOF) ok_ = false;
  ++rows_;
}

bool CsvWriter::flush() {
  if (!file_) return false;
  if (std::fflush(file_) != 0) ok_ = false;
  return ok_;
}

void CsvWriter::commit() {
  if (!file_) throw std::runtime_error(path_ + ": already committed");
  const bool flushed = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!(ok_ && flushed && closed)) {
    std::remove(tmp_path_.c_str());
    throw std::runtime_error(path_ + ": write failed");
  }
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    const std::string err = errnoText();
    std::remove(tmp_path_.c_str());
    throw std::runtime_error(path_ + ": cannot rename the temp file: " + err);
  }
}

std::vector<sim::Sample> readCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line) || line != csvHeader())
    throw std::runtime_error(path + ": line 1: not the uvms CSV header");
  std::vector<sim::Sample> out;
  long line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (static_cast<int>(cells.size()) != kColumns)
      throw std::runtime_error(path + ": line " + std::to_string(line_no) + ": expected " +
                               std::to_string(kColumns) + " columns");
    try {
      sim::Sample s;
      s.step = std::stol(cells[0]);
      s.t = std::stod(cells[1]);
      if (!sim::parseMode(cells[2], s.mode)) throw std::invalid_argument("mode");
      s.weight = std::stod(cells[3]);
      for (int g = 0; g < kGroupCount; ++g)
        for (int i = 0; i < plant::kDof; ++i)
          (*groupsOf(s, g))[i] = std::stod(cells[static_cast<std::size_t>(4 + g * 4 + i)]);
      const std::string& held = cells[static_cast<std::size_t>(kColumns - 1)];
      if (held != "0" && held != "1") throw std::invalid_argument("held");
      s.held = held == "1";
      out.push_back(s);
    } catch (const std::exception&) {
      throw std::runtime_error(path + ": line " + std::to_string(line_no) + ": bad value");
    }
  }
  return out;
}

OutputDir::OutputDir(std::string path) : path_(std::move(path)) {
  while (path_.size() > 1 && path_.back() == '/') path_.pop_back();
  tmp_ = path_ + ".tmp-" + std::to_string(::getpid());
  std::error_code ec;
  const fs::path parent = fs::path(path_).parent_path();
  if (!parent.empty()) fs::create_directories(parent, ec);
  fs::remove_all(tmp_, ec);
  if (!fs::create_directory(tmp_, ec))
    throw std::runtime_error(tmp_ + ": cannot create the folder: " + ec.message());
}

OutputDir::~OutputDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
}

std::string OutputDir::file(const std::string& name) const { return tmp_ + "/" + name; }

void OutputDir::commit() {
  std::error_code ec;
  const std::string old = path_ + ".old-" + std::to_string(::getpid());
  const bool existed = fs::exists(path_, ec);
  if (existed) {
    fs::remove_all(old, ec);
    fs::rename(path_, old, ec);
    if (ec) throw std::runtime_error(path_ + ": cannot move the old folder aside: " + ec.message());
  }
  fs::rename(tmp_, path_, ec);
  if (ec) {
    std::error_code ignored;
    if (existed) fs::rename(old, path_, ignored);  // put the old result back
    throw std::runtime_error(path_ + ": cannot rename the temp folder: " + ec.message());
  }
  committed_ = true;
  if (existed) fs::remove_all(old, ec);
}

namespace {
nlohmann::json perAxis(const std::function<double(int)>& value) {
  nlohmann::json out = nlohmann::json::object();
  for (int i = 0; i < plant::kDof; ++i) out[plant::kAxisNames[i]] = value(i);
  return out;
}
nlohmann::json vec(const Vec4& v) { return {v[0], v[1], v[2], v[3]}; }
// A ratio of two finite figures, or null (JSON has no infinity).
nlohmann::json ratio(double a, double b) {
  const double r = a / b;
  return std::isfinite(r) ? nlohmann::json(r) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json metricsJson(const sim::RunMetrics& m) {
  nlohmann::json axes = nlohmann::json::object();
  for (int i = 0; i < plant::kDof; ++i) {
    const sim::AxisMetrics& a = m.axes[i];
    axes[plant::kAxisNames[i]] = {
        {"rmse", a.rmse},
        {"iae", a.iae},
        {"itae", a.itae},
        {"max_abs_error", a.max_abs_error},
        {"overshoot", a.overshoot},
        {"energy", a.energy},
        {"total_variation", a.total_variation},
        {"peak_command", a.peak_command},
        {"saturated_time", a.saturated_time},
        {"damping_ratio", a.damping_identified ? nlohmann::json(a.damping_ratio) : nlohmann::json()},
        {"natural_frequency",
         a.damping_identified ? nlohmann::json(a.natural_frequency) : nlohmann::json()}};
  }
  return {{"axes", axes},
          {"link_rmse_after_switch", m.link_rmse_after_switch},
          {"pitch",
           {{"travel", m.pitch.travel},
            {"band", m.pitch.band},
            {"overshoot", m.pitch.overshoot},
            {"reversals", m.pitch.reversals}}},
          {"samples", m.samples}};
}

nlohmann::json claimsJson(const std::vector<sim::ClaimResult>& claims) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& c : claims) {
    nlohmann::json numbers = nlohmann::json::object();
    for (const auto& [k, v] : c.numbers) numbers[k] = v;
    out.push_back({{"id", c.id},
                   {"text", c.text},
                   {"reproduced", c.reproduced},
                   {"criterion", c.criterion},
                   {"numbers", numbers}});
  }
  return out;
}

nlohmann::json comparisonJson(const sim::RunMetrics& mpc, const sim::RunMetrics& rmpf,
                              bool mpc_finite, bool rmpf_finite) {
  bool every_axis = mpc_finite && rmpf_finite;
  for (int i = 0; i < plant::kDof; ++i)
    every_axis = every_axis && rmpf.axes[i].rmse <= mpc.axes[i].rmse;
  return {{"rmse_ratio", perAxis([&](int i) { return rmpf.axes[i].rmse / mpc.axes[i].rmse; })},
          {"peak_command_ratio",
           perAxis([&](int i) { return rmpf.axes[i].peak_command / mpc.axes[i].peak_command; })},
          {"link_rmse_after_switch_ratio",
           ratio(rmpf.link_rmse_after_switch, mpc.link_rmse_after_switch)},
          {"rmpf_rmse_at_most_mpc_every_axis", every_axis}};
}

namespace {
const char* sourceName(sim::EstimatorDesign::Source s) {
  switch (s) {
    case sim::EstimatorDesign::Source::kAuto: return "auto";
    case sim::EstimatorDesign::Source::kBandwidth: return "bandwidth";
    case sim::EstimatorDesign::Source::kGain: return "gain";
  }
  return "?";
}

nlohmann::json brief(const sim::RunOutcome& o) {
  return {{"finite", o.finite},
          {"rmse", perAxis([&](int i) { return o.metrics.axes[i].rmse; })},
          {"peak_command", perAxis([&](int i) { return o.metrics.axes[i].peak_command; })},
          {"link_rmse_after_switch", o.metrics.link_rmse_after_switch},
          {"pitch_reversals", o.metrics.pitch.reversals},
          {"pitch_overshoot", o.metrics.pitch.overshoot}};
}

nlohmann::json monteCarloJson(const sim::MonteCarloResult& r) {
  const double n = r.profiles > 0 ? r.profiles : 1;
  return {{"profiles", r.profiles},
          {"seed", r.spec.seed},
          {"amplitude_scale", r.spec.amplitude_scale},
          {"frequency_range_hz", {r.spec.min_frequency, r.spec.max_frequency}},
          {"all_axes_better", r.all_axes_better},
          {"fraction_all_axes_better", r.all_axes_better / n},
          {"fraction_better", perAxis([&](int i) { return r.axis_better[i] / n; })},
          {"median_rmse_ratio", perAxis([&](int i) { return r.median_ratio[i]; })},
          {"worst_rmse_ratio", perAxis([&](int i) { return r.worst_ratio[i]; })},
          {"worst_profile", {{"x", r.worst_profile[0]}, {"z", r.worst_profile[1]},
                             {"pitch", r.worst_profile[2]}, {"link", r.worst_profile[3]}}},
          {"mass_variation", r.spec.mass_variation},
          {"fraction_fuzzy_not_worse", perAxis([&](int i) { return r.fuzzy_not_worse[i] / n; })},
          {"median_rmse_ratio_to_no_fuzzy", perAxis([&](int i) { return r.fuzzy_median_ratio[i]; })},
          {"not_finite", r.not_finite}};
}
}  // namespace

nlohmann::json summaryJson(const sim::Scenario& scenario, const sim::PaperReport& report) {
  const sim::ComparisonResult& result = report.comparison;
  nlohmann::json mpc = metricsJson(result.mpc);
  mpc["finite"] = result.mpc_finite;
  nlohmann::json rmpf = metricsJson(result.rmpf);
  rmpf["finite"] = result.rmpf_finite;
  const sim::EstimatorDesign& d = scenario.estimator_design;
  nlohmann::json out = {
      {"scenario", scenario.name},
      {"dt", scenario.dt},
      {"duration", scenario.duration},
      {"estimator",
       {{"source", sourceName(d.source)},
        {"form", scenario.controller.estimator.form == estimator::Form::kPaper ? "paper"
                                                                                : "acceleration"},
        {"perturbation_frequency", d.perturbation_frequency},
        {"bandwidth", d.bandwidth},
        {"delay_limit", d.delay_limit},
        {"rule_limit", d.rule_limit},
        {"stable_limit", d.stable_limit},
        {"damping_ratio", d.damping_ratio},
        {"phase_margin_deg", d.phase_margin * 180.0 / 3.14159265358979323846},
        {"delay_margin", d.delay_margin},
        {"residual_share", d.residual_share},
        {"rejection_crossover", d.rejection_crossover},
        {"amplification_peak", d.amplification_peak},
        {"gain", vec(scenario.controller.estimator.gain)}}},
      {"actuator_limit", vec(scenario.safety.actuator_limit)},
      {"runs", {{"mpc", mpc}, {"rmpf", rmpf}}},
      {"comparison",
       comparisonJson(result.mpc, result.rmpf, result.mpc_finite, result.rmpf_finite)},
      {"claims", claimsJson(result.claims)}};

  nlohmann::json ablation = nlohmann::json::array();
  for (const auto& a : report.ablation) {
    nlohmann::json m = metricsJson(a.outcome.metrics);
    m["finite"] = a.outcome.finite;
    ablation.push_back({{"name", a.name}, {"description", a.description}, {"metrics", m}});
  }
  out["ablation"] = ablation;

  if (report.has_sweep) {
    nlohmann::json points = nlohmann::json::array();
    for (const auto& p : report.sweep.points) {
      nlohmann::json b = brief(p.rmpf);
      b["bandwidth"] = p.bandwidth;
      b["within_rule"] = p.within_rule;
      points.push_back(b);
    }
    out["sweep"] = {{"default_bandwidth", report.sweep.default_bandwidth},
                    {"delay_limit", report.sweep.delay_limit},
                    {"rule_limit", report.sweep.rule_limit},
                    {"stable_limit", report.sweep.stable_limit},
                    {"mpc", brief(report.sweep.mpc)},
                    {"points", points}};
  }

  nlohmann::json rob = nlohmann::json::array();
  for (const auto& r : report.robustness) {
    nlohmann::json claims = nlohmann::json::array();
    for (const auto& c : r.result.claims) claims.push_back({{"id", c.id}, {"reproduced", c.reproduced}});
    rob.push_back({{"group", r.group},
                   {"name", r.name},
                   {"claims", claims},
                   {"mpc", brief({r.result.mpc, r.result.mpc_finite})},
                   {"rmpf", brief({r.result.rmpf, r.result.rmpf_finite})},
                   {"comparison", comparisonJson(r.result.mpc, r.result.rmpf, r.result.mpc_finite,
                                                 r.result.rmpf_finite)}});
  }
  out["robustness"] = rob;
  nlohmann::json mc = nlohmann::json::array();
  for (const auto& m : report.monte_carlo) mc.push_back(monteCarloJson(m));
  out["monte_carlo"] = mc;
  return out;
}

namespace {
std::string fixed(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}
std::string rmseLine(const sim::RunMetrics& m) {
  std::string out;
  for (int i = 0; i < plant::kDof; ++i)
    out += std::string(i ? ", " : "") + plant::kAxisNames[i] + " " + fixed(m.axes[i].rmse);
  return out;
}
}  // namespace

std::vector<std::string> reportLines(const sim::Scenario& scenario, const sim::PaperReport& report) {
  std::vector<std::string> lines;
  const sim::EstimatorDesign& d = scenario.estimator_design;
  std::string why = "from the file";
  if (d.source == sim::EstimatorDesign::Source::kAuto) {
    const double decade = sim::kDecade * d.perturbation_frequency;
    why = d.bandwidth >= decade        ? "a decade above " + fixed(d.perturbation_frequency) + " rad/s"
          : d.bandwidth >= d.delay_limit ? "delay margin = the " + fixed(scenario.safety.command_timeout * 1e3) +
                                               " ms command timeout; a decade above would be " + fixed(decade)
                                         : "the sampling rule; a decade above would be " + fixed(decade);
  }
  lines.push_back("estimator bandwidth " + fixed(d.bandwidth) + " rad/s (" + why +
                  "; sampling rule limit " + fixed(d.rule_limit) + ", stable below " +
                  fixed(d.stable_limit) + "); least pole damping " + fixed(d.damping_ratio) +
                  ", delay margin " + fixed(d.delay_margin * 1e3) + " ms");
  if (d.delay_margin < scenario.safety.command_timeout)
    lines.push_back("warning: the estimator loop's delay margin (" + fixed(d.delay_margin * 1e3) +
                    " ms) is below the command timeout (" +
                    fixed(scenario.safety.command_timeout * 1e3) +
                    " ms): a command late by that much can destabilise it");
  const sim::ComparisonResult& c = report.comparison;
  lines.push_back("RMSE mpc:  " + rmseLine(c.mpc) + (c.mpc_finite ? "" : " (diverged)"));
  lines.push_back("RMSE rmpf: " + rmseLine(c.rmpf) + (c.rmpf_finite ? "" : " (diverged)"));
  for (const auto& claim : c.claims)
    lines.push_back("claim " + claim.id + ": " + (claim.reproduced ? "REPRODUCED" : "NOT reproduced"));
  for (const auto& a : report.ablation)
    lines.push_back("ablation " + a.name + ": " + rmseLine(a.outcome.metrics) +
                    (a.outcome.finite ? "" : " (diverged)"));
  long worse = 0;
  for (const auto& r : report.robustness)
    for (int i = 0; i < plant::kDof; ++i) worse += r.result.rmpf.axes[i].rmse > r.result.mpc.axes[i].rmse;
  if (!report.robustness.empty())
    lines.push_back("robustness: " + std::to_string(report.robustness.size()) + " cases, RMPF RMSE " +
                    "above MPC's on " + std::to_string(worse) + " axis-cases");
  for (const auto& m : report.monte_carlo)
    lines.push_back("monte carlo up to " + fixed(m.spec.max_frequency) + " Hz" +
                    (m.spec.mass_variation ? "" : ", constant link mass") +
                    ": RMPF <= MPC on every axis in " +
                    std::to_string(m.all_axes_better) + " of " + std::to_string(m.profiles) +
                    " profiles; worst RMPF/MPC x " + fixed(m.worst_ratio[0]) + ", z " +
                    fixed(m.worst_ratio[1]) + ", pitch " + fixed(m.worst_ratio[2]) + ", link " +
                    fixed(m.worst_ratio[3]) + "; the fuzzy term not worse in x " +
                    std::to_string(m.fuzzy_not_worse[0]) + ", z " + std::to_string(m.fuzzy_not_worse[1]) +
                    ", pitch " + std::to_string(m.fuzzy_not_worse[2]) + ", link " +
                    std::to_string(m.fuzzy_not_worse[3]));
  return lines;
}

}  // namespace uvms::io
