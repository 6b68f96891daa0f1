#include "progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <utility>


namespace uvms::launch {

namespace {
/// Field i of a CSV line without quoting (the recorder writes none), or "" if absent.
std::string field(const std::string& line, int i) {
  std::size_t start = 0;
  for (int k = 0; k < i; ++k) {
    start = line.find(',', start);
    if (start == std::string::npos) return {};
    ++start;
  }
  const std::size_t end = line.find(',', start);
  return line.substr(start, end == std::string::npos ? std::string::npos : end - start);
}
}  // namespace

bool progressWanted(const std::string& mode) {
  if (mode == "always") return true;
  if (mode == "never") return false;
  if (mode == "auto") return ::isatty(STDERR_FILENO) == 1;
  throw std::invalid_argument("--progress: '" + mode + "' is not allowed (auto, always, never)");
}

Progress::Progress(std::string label, std::string csv_path, double total_s, bool enabled,
                   bool track)
    : label_(std::move(label)),
      path_(std::move(csv_path)),
      total_s_(total_s),
      enabled_(enabled),
      track_(track) {}

void Progress::readNew() {
  // The recorder writes <csv>.tmp and renames it when complete (same bytes, so the offset
  // carries over); it flushes every 0.1 s while rows come in.
  std::ifstream in(path_ + ".tmp", std::ios::binary);
  if (!in) in.open(path_, std::ios::binary);
  if (!in) return;  // not created yet
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  if (size < offset_) {  // replaced: start again
    offset_ = 0;
    partial_.clear();
  }
  if (size == offset_) return;
  in.seekg(static_cast<std::streamoff>(offset_));
  std::string chunk(static_cast<std::size_t>(size - offset_), '\0');
  in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
  chunk.resize(static_cast<std::size_t>(in.gcount()));
  offset_ += chunk.size();
  partial_ += chunk;
  std::size_t begin = 0;
  std::string last;
  for (std::size_t nl; (nl = partial_.find('\n', begin)) != std::string::npos; begin = nl + 1) {
    std::string line = partial_.substr(begin, nl - begin);
    if (t_col_ < 0) {  // the header
      for (int i = 0;; ++i) {
        const std::string name = field(line, i);
        if (name.empty()) break;
        if (name == "t") t_col_ = i;
        if (name == "mode") mode_col_ = i;
      }
      if (t_col_ < 0) t_col_ = 1;
      continue;
    }
    ++rows_;
    last = std::move(line);
  }
  partial_.erase(0, begin);
  if (last.empty()) return;
  try {
    sim_t_ = std::stod(field(last, t_col_));
  } catch (const std::exception&) {
    // a malformed row changes nothing on the line
  }
  if (mode_col_ >= 0) mode_ = field(last, mode_col_);
}

void Progress::draw(double wall_s) {
  const double pct = total_s_ > 0.0 ? 100.0 * sim_t_ / total_s_ : 0.0;
  const double rtf = wall_s > 0.0 ? sim_t_ / wall_s : 0.0;
  std::fprintf(stderr, "\r%s: t %.2f / %.2f s (%3.0f%%)  real-time x%.2f  mode %s  rows %llu   ",
               label_.c_str(), sim_t_, total_s_, pct, rtf, mode_.empty() ? "-" : mode_.c_str(),
               static_cast<unsigned long long>(rows_));
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::poll(double wall_s) {
  if (!(enabled_ || track_) || (last_draw_ >= 0.0 && wall_s - last_draw_ < 0.5)) return;
  last_draw_ = wall_s;
  readNew();
  if (enabled_) draw(wall_s);
}

void Progress::finish(double wall_s) {
  if (!enabled_) return;
  readNew();
  if (!drawn_ && rows_ == 0) return;
  draw(wall_s);
  std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace uvms::launch
