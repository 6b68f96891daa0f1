#pragma once
/// @file Recording formats: the per-step CSV (shared with the DDS recorder) and
/// summary.json. Every output is written completely or not at all (temp + rename).
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <uvms/app/files.hpp>
#include <uvms/sim/paper.hpp>

namespace uvms::io {

using plant::Vec4;

/// "step,t,mode,weight,q_x,..,q_link,qd_*,ref_*,refd_*,tau_*,tau_mpc_*,dest_*,rho_*,ufz_*,dist_*,
/// taua_*,held" (ref = q_d, refd = qd_d, tau = the command, dest = delta_est, ufz = u_fuzzy,
/// dist = disturbance, taua = what the actuators applied, held = 1 when the plant's hold law
/// drove the step).
std::string csvHeader();

/// Streaming CSV writer: rows go to "<path>.tmp" (constant memory); commit() renames it to
/// path. Destroyed without commit (e.g. on an exception), it removes the temp file.
/// Numbers are written with %.17g, so reading them back gives the same doubles.
class CsvWriter final : public sim::SampleSink {
 public:
  /// Throws std::runtime_error when the temp file cannot be created.
  explicit CsvWriter(std::string path);
  ~CsvWriter() override;
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void consume(const sim::Sample& s) override;
  /// Hands the buffered rows to the temp file (a reader following it sees them); the
  /// file is still renamed only by commit(). False when the write failed.
  bool flush();
  /// Flushes, checks every write succeeded, renames. Throws std::runtime_error.
  void commit();
  long rows() const { return rows_; }

 private:
  std::string path_;
  std::string tmp_path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  long rows_ = 0;
  bool ok_ = true;
};

/// Reads a CSV written by CsvWriter back. Throws std::runtime_error on a malformed file.
std::vector<sim::Sample> readCsv(const std::string& path);

/// An output folder filled in a temp sibling ("<path>.tmp-<pid>") and swapped in by
/// commit(): an existing folder at path is replaced only then. Destroyed without commit,
/// the temp folder is removed.
class OutputDir {
 public:
  /// Throws std::runtime_error when the temp folder cannot be created.
  explicit OutputDir(std::string path);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  /// Path of a file inside the temp folder.
  std::string file(const std::string& name) const;
  void commit();

 private:
  std::string path_;
  std::string tmp_;
  bool committed_ = false;
};

/// summary.json content (docs/scenario.md, "Outputs").
nlohmann::json summaryJson(const sim::Scenario& scenario, const sim::PaperReport& report);
/// The report in a few human lines (estimator, RMSE, claims, ablation, Monte-Carlo sets), for
/// the tools' logs.
std::vector<std::string> reportLines(const sim::Scenario& scenario, const sim::PaperReport& report);
/// RMPF vs MPC: per-axis RMSE and peak-command ratios, link ratio after the switch.
nlohmann::json comparisonJson(const sim::RunMetrics& mpc, const sim::RunMetrics& rmpf,
                              bool mpc_finite, bool rmpf_finite);
nlohmann::json metricsJson(const sim::RunMetrics& m);
nlohmann::json claimsJson(const std::vector<sim::ClaimResult>& claims);

}  // namespace uvms::io
