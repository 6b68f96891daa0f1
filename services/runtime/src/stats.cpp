#include <uvms/runtime/stats.hpp>

#include <algorithm>
#include <cmath>

namespace uvms::runtime {

SampleSet::SampleSet(std::size_t window_capacity) : window_(window_capacity) {}

void SampleSet::add(double us) {
  run_.add(us);
  if (window_size_ < window_.size()) window_[window_size_++] = us;
}

Percentiles SampleSet::takeWindow() {
  Percentiles p;
  p.count = window_size_;
  if (window_size_ == 0) return p;
  auto begin = window_.begin();
  auto end = begin + static_cast<std::ptrdiff_t>(window_size_);
  auto nth = [&](double q) {
    auto i = static_cast<std::ptrdiff_t>(std::ceil(q * static_cast<double>(window_size_))) - 1;
    i = std::max<std::ptrdiff_t>(0, i);
    std::nth_element(begin, begin + i, end);
    return *(begin + i);
  };
  p.p50 = nth(0.50);
  p.p99 = nth(0.99);
  p.max = *std::max_element(begin, end);
  window_size_ = 0;
  return p;
}

Percentiles SampleSet::run() const {
  Percentiles p;
  p.count = run_.count();
  p.p50 = run_.quantile(0.50);
  p.p99 = run_.quantile(0.99);
  p.max = run_.max();
  return p;
}

nlohmann::json SampleSet::json() const {
  return nlohmann::json{{"count", run_.count()},
                        {"mean_us", run_.mean()},
                        {"p50_us", run_.quantile(0.50)},
                        {"p99_us", run_.quantile(0.99)},
                        {"max_us", run_.max()}};
}

}  // namespace uvms::runtime
