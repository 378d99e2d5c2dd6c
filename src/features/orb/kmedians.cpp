#include "features/orb/kmedians.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <unordered_map>

#include "common/error.h"

namespace geoflow {
namespace {

// Per-bit counts of the ones among the descriptors added (a shift-mask-add loop the compiler
// vectorises; cheap for the many tiny clusters of the deep levels too).
struct BitCounter {
  std::array<uint32_t, 256> ones{};
  uint32_t count = 0;

  void add(const BinaryDescriptor& d) {
    for (int w = 0; w < 4; ++w) {
      const uint64_t x = d.words[w];
      uint32_t* c = ones.data() + 64 * w;
      for (int b = 0; b < 64; ++b) c[b] += static_cast<uint32_t>((x >> b) & 1u);
    }
    ++count;
  }
  BinaryDescriptor median() const {
    BinaryDescriptor m;
    if (count == 0) return m;
    for (int w = 0; w < 4; ++w) {
      uint64_t x = 0;
      for (int b = 0; b < 64; ++b) {
        if (2 * ones[64 * w + b] >= count) x |= uint64_t{1} << b;
      }
      m.words[w] = x;
    }
    return m;
  }
};

// Index of the first nearest centre.
GEOFLOW_POPCNT_MEMBER_CLONES int nearest_centre(const BinaryDescriptor& d,
                                             const std::vector<BinaryDescriptor>& centres) {
  int best = 0;
  int best_distance = hamming_distance(d, centres[0]);
  for (std::size_t c = 1; c < centres.size(); ++c) {
    const int dist = hamming_distance(d, centres[c]);
    if (dist < best_distance) {
      best_distance = dist;
      best = static_cast<int>(c);
    }
  }
  return best;
}

// Removes centres no member chose, renumbering the assignment.
void drop_empty_centres(KMediansResult* result) {
  std::vector<int> used(result->centres.size(), 0);
  for (int a : result->assignment) used[static_cast<std::size_t>(a)] = 1;
  std::vector<int> remap(result->centres.size(), -1);
  std::vector<BinaryDescriptor> kept;
  for (std::size_t c = 0; c < result->centres.size(); ++c) {
    if (used[c]) {
      remap[c] = static_cast<int>(kept.size());
      kept.push_back(result->centres[c]);
    }
  }
  if (kept.size() == result->centres.size()) return;
  for (int& a : result->assignment) a = remap[static_cast<std::size_t>(a)];
  result->centres = std::move(kept);
}

// Greedy k-means++: each new centre is the best (lowest total squared distance afterwards) of
// a few candidates drawn with probability proportional to the squared distance to the nearest
// chosen centre. In Hamming space clusters are only a few times tighter than the gaps between
// them, so single-draw k-means++ often seeds one cluster twice; the candidates fix most of that.
GEOFLOW_POPCNT_MEMBER_CLONES std::vector<BinaryDescriptor> seed_kmeanspp(
    const std::vector<BinaryDescriptor>& all, const std::vector<uint32_t>& members, int k,
    uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::size_t n = members.size();
  const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k)));
  std::vector<BinaryDescriptor> centres;
  std::uniform_int_distribution<std::size_t> first(0, n - 1);
  centres.push_back(all[members[first(rng)]]);
  std::vector<double> d2(n), candidate_d2(n), best_d2(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double d = hamming_distance(all[members[i]], centres[0]);
    d2[i] = d * d;
  }
  std::vector<double> cumulative(n);
  while (static_cast<int>(centres.size()) < k) {
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) cumulative[i] = total += d2[i];
    if (!(total > 0.0)) break;  // every member equals a chosen centre
    std::uniform_real_distribution<double> pick(0.0, total);
    double best_potential = -1.0;
    std::size_t best = 0;
    for (int t = 0; t < trials; ++t) {
      std::size_t chosen = static_cast<std::size_t>(
          std::upper_bound(cumulative.begin(), cumulative.end(), pick(rng)) - cumulative.begin());
      if (chosen >= n) chosen = n - 1;
      while (d2[chosen] == 0.0 && chosen > 0) --chosen;  // rounding at the ends of the sum
      if (d2[chosen] == 0.0) continue;
      double potential = 0.0;
      const BinaryDescriptor& c = all[members[chosen]];
      for (std::size_t i = 0; i < n; ++i) {
        const double d = hamming_distance(all[members[i]], c);
        candidate_d2[i] = std::min(d2[i], d * d);
        potential += candidate_d2[i];
      }
      if (best_potential < 0.0 || potential < best_potential) {
        best_potential = potential;
        best = chosen;
        best_d2.swap(candidate_d2);
      }
    }
    if (best_potential < 0.0) break;
    centres.push_back(all[members[best]]);
    d2.swap(best_d2);
  }
  return centres;
}

}  // namespace

BinaryDescriptor bitwise_median(const std::vector<BinaryDescriptor>& all,
                                const std::vector<uint32_t>& members) {
  BitCounter counter;
  for (uint32_t m : members) counter.add(all[m]);
  return counter.median();
}

KMediansResult binary_kmedians(const std::vector<BinaryDescriptor>& all,
                               const std::vector<uint32_t>& members, const KMediansOptions& options,
                               uint64_t seed) {
  if (options.k < 1) throw Error("k-medians: k must be >= 1");
  if (options.max_iterations < 1) throw Error("k-medians: max_iterations must be >= 1");
  KMediansResult result;
  if (members.empty()) {
    result.converged = true;
    return result;
  }
  for (uint32_t m : members) {
    if (m >= all.size()) throw Error("k-medians: member index out of range");
  }

  // Few distinct descriptors: each is its own cluster (no clustering needed).
  {
    std::vector<BinaryDescriptor> distinct;
    std::vector<BinaryDescriptor> sorted;
    bool few = true;
    for (uint32_t m : members) {
      const BinaryDescriptor& d = all[m];
      const auto it = std::lower_bound(sorted.begin(), sorted.end(), d);
      if (it != sorted.end() && *it == d) continue;
      if (static_cast<int>(distinct.size()) == options.k) {
        few = false;
        break;
      }
      sorted.insert(it, d);
      distinct.push_back(d);
    }
    if (few) {
      result.centres = distinct;
      result.assignment.reserve(members.size());
      for (uint32_t m : members)
        result.assignment.push_back(nearest_centre(all[m], result.centres));
      result.converged = true;
      return result;
    }
  }

  result.centres = seed_kmeanspp(all, members, options.k, seed);
  result.assignment.assign(members.size(), -1);
  for (int iteration = 1;; ++iteration) {
    bool changed = false;
    for (std::size_t i = 0; i < members.size(); ++i) {
      const int c = nearest_centre(all[members[i]], result.centres);
      if (c != result.assignment[i]) {
        result.assignment[i] = c;
        changed = true;
      }
    }
    result.iterations = iteration;
    if (!changed) {
      result.converged = true;
      break;
    }
    if (iteration >= options.max_iterations) break;
    std::vector<BitCounter> counters(result.centres.size());
    for (std::size_t i = 0; i < members.size(); ++i) {
      counters[static_cast<std::size_t>(result.assignment[i])].add(all[members[i]]);
    }
    for (std::size_t c = 0; c < counters.size(); ++c) {
      if (counters[c].count > 0) result.centres[c] = counters[c].median();
    }
    // An empty cluster (typically a duplicate of another centre) restarts at the member
    // farthest from its centre, which usually splits two true clusters merged into one.
    std::vector<char> taken(members.size(), 0);
    for (std::size_t c = 0; c < counters.size(); ++c) {
      if (counters[c].count > 0) continue;
      int far_distance = 0;
      std::size_t far = members.size();
      for (std::size_t i = 0; i < members.size(); ++i) {
        const int d = hamming_distance(
            all[members[i]], result.centres[static_cast<std::size_t>(result.assignment[i])]);
        if (!taken[i] && d > far_distance) {
          far_distance = d;
          far = i;
        }
      }
      if (far == members.size()) continue;  // everything sits on a centre: stays empty, dropped
      taken[far] = 1;
      result.centres[c] = all[members[far]];
    }
  }
  drop_empty_centres(&result);
  return result;
}

}  // namespace geoflow
