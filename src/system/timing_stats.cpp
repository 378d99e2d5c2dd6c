#include "system/timing_stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace geoflow {

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(position));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = position - static_cast<double>(lo);
  return values[lo] + frac * (values[hi] - values[lo]);
}

SeriesSummary Series::summary() const {
  SeriesSummary s;
  s.count = values_.size();
  if (values_.empty()) return s;
  s.total = std::accumulate(values_.begin(), values_.end(), 0.0);
  s.mean = s.total / static_cast<double>(values_.size());
  s.median = quantile(values_, 0.5);
  s.p95 = quantile(values_, 0.95);
  s.min = *std::min_element(values_.begin(), values_.end());
  s.max = *std::max_element(values_.begin(), values_.end());
  return s;
}

}  // namespace geoflow
