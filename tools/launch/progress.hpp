#pragma once
/// @file The status line of a running distributed run: follows the recorder's CSV as it
/// grows and shows simulated time, percent done, real-time factor and mode on stderr.
#include <cstdint>
#include <string>

namespace uvms::launch {

/// --progress: "auto" shows the line only when stderr is a terminal, so logs and pipes stay
/// clean; "always" and "never" force it. Throws std::invalid_argument for anything else.
bool progressWanted(const std::string& mode);

/// Reads only the bytes appended to the CSV (while recording: its .tmp) since the previous poll (a poll costs a stat
/// and a small read), keeps the newest complete row's t and mode, and redraws one line
/// ("\r", no scrolling) at most twice a second.
class Progress {
 public:
  /// total_s: the scenario duration [s]; enabled false draws nothing; track true follows
  /// the file anyway (for rows(), the stall watch), at the same twice-a-second cadence.
  Progress(std::string label, std::string csv_path, double total_s, bool enabled,
           bool track = false);
  /// Rows (steps) seen in the file so far.
  std::uint64_t rows() const { return rows_; }
  /// wall_s: seconds since the run started.
  void poll(double wall_s);
  /// Draws the final state and ends the line (only if something was drawn).
  void finish(double wall_s);

 private:
  void readNew();
  void draw(double wall_s);

  std::string label_;
  std::string path_;
  double total_s_;
  bool enabled_;
  bool track_;
  std::uint64_t offset_ = 0;
  std::string partial_;    // bytes after the last newline
  int t_col_ = -1;         // column of "t" (from the header)
  int mode_col_ = -1;      // column of "mode"
  double sim_t_ = 0.0;     // newest row's t [s]
  std::string mode_;
  std::uint64_t rows_ = 0;
  double last_draw_ = -1.0;
  bool drawn_ = false;
};

}  // namespace uvms::launch
