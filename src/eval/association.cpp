#include "eval/association.h"

#include <algorithm>
#include <string>
#include <tuple>

#include "common/error.h"

namespace geoflow {
namespace {

void check_increasing(const std::vector<int64_t>& t, const char* name) {
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] <= t[i - 1]) {
      throw Error(std::string("timestamp association: ") + name + " timestamps are not strictly increasing at index " +
                  std::to_string(i));
    }
  }
}

}  // namespace

std::vector<TimestampMatch> associate_timestamps(const std::vector<int64_t>& est_ns,
                                                 const std::vector<int64_t>& gt_ns, int64_t max_dt_ns) {
  if (max_dt_ns < 0) throw Error("timestamp association: negative maximum time difference");
  check_increasing(est_ns, "estimated");
  check_increasing(gt_ns, "ground-truth");

  // All candidate pairs inside the window; both lists are sorted, so each estimate's window is
  // a contiguous range of ground-truth indices.
  std::vector<TimestampMatch> candidates;
  std::size_t lo = 0;
  for (std::size_t i = 0; i < est_ns.size(); ++i) {
    const int64_t t = est_ns[i];
    while (lo < gt_ns.size() && gt_ns[lo] < t && t - gt_ns[lo] > max_dt_ns) ++lo;
    for (std::size_t j = lo; j < gt_ns.size(); ++j) {
      if (gt_ns[j] > t && gt_ns[j] - t > max_dt_ns) break;
      candidates.push_back({i, j, t - gt_ns[j]});
    }
  }
  auto abs_dt = [](const TimestampMatch& m) { return m.dt_ns < 0 ? -m.dt_ns : m.dt_ns; };
  std::sort(candidates.begin(), candidates.end(), [&](const TimestampMatch& a, const TimestampMatch& b) {
    return std::make_tuple(abs_dt(a), a.est_index, a.gt_index) < std::make_tuple(abs_dt(b), b.est_index, b.gt_index);
  });

  std::vector<char> est_used(est_ns.size(), 0), gt_used(gt_ns.size(), 0);
  std::vector<TimestampMatch> matches;
  for (const TimestampMatch& c : candidates) {
    if (est_used[c.est_index] || gt_used[c.gt_index]) continue;
    est_used[c.est_index] = gt_used[c.gt_index] = 1;
    matches.push_back(c);
  }
  std::sort(matches.begin(), matches.end(),
            [](const TimestampMatch& a, const TimestampMatch& b) { return a.est_index < b.est_index; });
  return matches;
}

}  // namespace geoflow
