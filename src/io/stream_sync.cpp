#include "io/stream_sync.h"

#include <algorithm>
#include <tuple>

namespace geoflow {

StreamSyncResult synchronize_streams(const std::vector<std::vector<int64_t>>& timestamps,
                                     int64_t tolerance_ns) {
  StreamSyncResult result;
  const std::size_t n = timestamps.size();
  if (n == 0) return result;
  std::vector<std::size_t> head(n, 0);
  while (true) {
    bool any_done = false;
    for (std::size_t k = 0; k < n; ++k) any_done = any_done || head[k] >= timestamps[k].size();
    if (any_done) break;
    int64_t t_min = timestamps[0][head[0]];
    int64_t t_max = t_min;
    for (std::size_t k = 1; k < n; ++k) {
      t_min = std::min(t_min, timestamps[k][head[k]]);
      t_max = std::max(t_max, timestamps[k][head[k]]);
    }
    if (t_max - t_min <= tolerance_ns) {
      result.groups.push_back(head);
      for (std::size_t k = 0; k < n; ++k) ++head[k];
      continue;
    }
    // Some head lies beyond t_min + tolerance: every stream at t_min has lost its chance.
    for (std::size_t k = 0; k < n; ++k) {
      if (timestamps[k][head[k]] == t_min) {
        result.unmatched.emplace_back(k, head[k]);
        ++head[k];
      }
    }
  }
  // Whatever is left in the other streams once one stream has ended cannot be matched either.
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = head[k]; i < timestamps[k].size(); ++i) result.unmatched.emplace_back(k, i);
  }
  std::sort(result.unmatched.begin(), result.unmatched.end(),
            [&](const auto& x, const auto& y) {
              return std::make_tuple(timestamps[x.first][x.second], x.first) <
                     std::make_tuple(timestamps[y.first][y.second], y.first);
            });
  return result;
}

std::vector<long> associate_nearest(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                    int64_t tolerance_ns) {
  std::vector<std::tuple<int64_t, std::size_t, std::size_t>> candidates;  // (|dt|, i, j)
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto it = std::lower_bound(b.begin(), b.end(), a[i] - tolerance_ns);
    for (; it != b.end() && *it <= a[i] + tolerance_ns; ++it) {
      const int64_t dt = *it > a[i] ? *it - a[i] : a[i] - *it;
      candidates.emplace_back(dt, i, static_cast<std::size_t>(it - b.begin()));
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<long> match(a.size(), -1);
  std::vector<bool> used(b.size(), false);
  for (const auto& [dt, i, j] : candidates) {
    (void)dt;
    if (match[i] >= 0 || used[j]) continue;
    match[i] = static_cast<long>(j);
    used[j] = true;
  }
  return match;
}

}  // namespace geoflow
