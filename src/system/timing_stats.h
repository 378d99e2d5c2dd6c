// Per-frame series of a run (stage times in milliseconds, tracked-feature counts) and their
// robust summaries (median, 95th percentile); Stopwatch (common/stopwatch.h) comes with them.
#pragma once

#include <cstddef>
#include <vector>

#include "common/stopwatch.h"

namespace geoflow {

struct SeriesSummary {
  std::size_t count = 0;
  double mean = 0.0;
  double median = 0.0;
  double p95 = 0.0;
  double min = 0.0;
  double max = 0.0;
  double total = 0.0;
};

// Values in the order added; summary() sorts a copy, so adding stays O(1).
class Series {
 public:
  void add(double value) { values_.push_back(value); }
  std::size_t size() const { return values_.size(); }
  bool empty() const { return values_.empty(); }
  const std::vector<double>& values() const { return values_; }
  SeriesSummary summary() const;

 private:
  std::vector<double> values_;
};

// The q-quantile (0 <= q <= 1) of `values` with linear interpolation between order statistics
// (q = 0.5 is the median: the mean of the two middle values for an even count); 0 when empty.
double quantile(std::vector<double> values, double q);

}  // namespace geoflow
