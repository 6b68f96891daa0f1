#include <uvms/app/io.hpp>

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace uvms::io {

namespace fs = std::filesystem;

namespace {
constexpr const char* kGroups[] = {"q", "qd", "ref", "refd", "tau", "tau_mpc",
                                   "dest", "rho", "ufz", "dist"};
constexpr int kGroupCount = 10;
constexpr int kColumns = 4 + kGroupCount * plant::kDof;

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
    default: return &s.disturbance;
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
  return h;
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

nlohmann::json metricsJson(const sim::RunMetrics& m) {
  nlohmann::json axes = nlohmann::json::object();
  for (int i = 0; i < plant::kDof; ++i) {
    const sim::AxisMetrics& a = m.axes[i];
    axes[plant::kAxisNames[i]] = {{"rmse", a.rmse},
                                  {"iae", a.iae},
                                  {"itae", a.itae},
                                  {"max_abs_error", a.max_abs_error},
                                  {"overshoot", a.overshoot},
                                  {"energy", a.energy},
                                  {"total_variation", a.total_variation}};
  }
  return {{"axes", axes},
          {"link_rmse_after_switch", m.link_rmse_after_switch},
          {"pitch_peak_ratio", m.pitch_peak_ratio},
          {"pitch_first_peak", m.pitch_first_peak},
          {"pitch_second_peak", m.pitch_second_peak},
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

namespace {
nlohmann::json keyNumbers(const sim::RunMetrics& m, bool finite) {
  return {{"link_rmse_after_switch", m.link_rmse_after_switch},
          {"pitch_peak_ratio", m.pitch_peak_ratio},
          {"finite", finite}};
}
}  // namespace

nlohmann::json summaryJson(const sim::Scenario& scenario, const sim::ComparisonResult& result,
                           const std::vector<sim::RobustnessResult>& robustness) {
  nlohmann::json mpc = metricsJson(result.mpc);
  mpc["finite"] = result.mpc_finite;
  nlohmann::json rmpf = metricsJson(result.rmpf);
  rmpf["finite"] = result.rmpf_finite;
  nlohmann::json rob = nlohmann::json::array();
  for (const auto& r : robustness) {
    nlohmann::json claims = nlohmann::json::array();
    for (const auto& c : r.result.claims) claims.push_back({{"id", c.id}, {"reproduced", c.reproduced}});
    rob.push_back({{"variant", r.variant.name},
                   {"disturbance_scale", r.variant.disturbance_scale},
                   {"nominal_scale", r.variant.nominal_scale},
                   {"claims", claims},
                   {"mpc", keyNumbers(r.result.mpc, r.result.mpc_finite)},
                   {"rmpf", keyNumbers(r.result.rmpf, r.result.rmpf_finite)}});
  }
  return {{"scenario", scenario.name},
          {"dt", scenario.dt},
          {"duration", scenario.duration},
          {"runs", {{"mpc", mpc}, {"rmpf", rmpf}}},
          {"claims", claimsJson(result.claims)},
          {"robustness", rob}};
}

}  // namespace uvms::io
