#include "map/descriptor_medoid.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.h"
#include "features/popcount_clones.h"

namespace geoflow {
namespace {

// Pairwise Hamming distances of 32-byte rows into the symmetric n x n matrix `d` (diagonal 0).
GEOFLOW_POPCNT_CLONES void hamming_matrix(const std::vector<const uint8_t*>& rows, uint16_t* d) {
  const std::size_t n = rows.size();
  for (std::size_t i = 0; i < n; ++i) {
    uint64_t a[4];
    std::memcpy(a, rows[i], 32);
    d[i * n + i] = 0;
    for (std::size_t j = i + 1; j < n; ++j) {
      uint64_t b[4];
      std::memcpy(b, rows[j], 32);
      const auto bits = static_cast<uint16_t>(__builtin_popcountll(a[0] ^ b[0]) + __builtin_popcountll(a[1] ^ b[1]) +
                                              __builtin_popcountll(a[2] ^ b[2]) + __builtin_popcountll(a[3] ^ b[3]));
      d[i * n + j] = bits;
      d[j * n + i] = bits;
    }
  }
}

template <typename T>
std::size_t least_median_row(const std::vector<T>& dist, std::size_t n) {
  const std::size_t mid = (n - 1) / 2;
  std::vector<T> row(n);
  std::size_t best_i = 0;
  T best = T();
  for (std::size_t i = 0; i < n; ++i) {
    std::copy(dist.begin() + static_cast<std::ptrdiff_t>(i * n), dist.begin() + static_cast<std::ptrdiff_t>((i + 1) * n),
              row.begin());
    std::nth_element(row.begin(), row.begin() + static_cast<std::ptrdiff_t>(mid), row.end());
    if (i == 0 || row[mid] < best) {
      best = row[mid];
      best_i = i;
    }
  }
  return best_i;
}

}  // namespace

std::size_t least_median_distance_index(DescriptorKind kind, const std::vector<const uint8_t*>& rows, int row_bytes) {
  const std::size_t n = rows.size();
  if (n <= 2) return 0;  // the median of {0, d} (or {0}) is 0 for every row: the first wins
  if (kind == DescriptorKind::kBinary256) {
    if (row_bytes != 32) throw Error("least_median_distance_index: binary rows must be 32 bytes");
    std::vector<uint16_t> dist(n * n);
    hamming_matrix(rows, dist.data());
    if (n < 64) return least_median_row(dist, n);  // below that a copy and nth_element is quicker
    // Each row's median from a histogram of its distances (0..256): n counts and a short scan
    // instead of a copy and nth_element, and a row stops as soon as it cannot beat the best.
    const std::size_t mid = (n - 1) / 2;
    std::size_t best_i = 0;
    int best = 257;
    std::vector<uint32_t> histogram(257);
    for (std::size_t i = 0; i < n; ++i) {
      std::fill(histogram.begin(), histogram.end(), 0u);
      const uint16_t* row = dist.data() + i * n;
      for (std::size_t j = 0; j < n; ++j) ++histogram[row[j]];
      std::size_t below = 0;  // distances < v
      for (int v = 0; v < best; ++v) {
        below += histogram[static_cast<std::size_t>(v)];
        if (below > mid) {  // element mid of the sorted row is v
          best = v;
          best_i = i;
          break;
        }
      }
    }
    return best_i;
  }
  if (row_bytes <= 0 || row_bytes % static_cast<int>(sizeof(float)) != 0) {
    throw Error("least_median_distance_index: float rows must be a whole number of floats");
  }
  const std::size_t dims = static_cast<std::size_t>(row_bytes) / sizeof(float);
  std::vector<double> dist(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      double sum = 0.0;
      for (std::size_t k = 0; k < dims; ++k) {
        float a, b;
        std::memcpy(&a, rows[i] + k * sizeof(float), sizeof(float));
        std::memcpy(&b, rows[j] + k * sizeof(float), sizeof(float));
        const double e = static_cast<double>(a) - b;
        sum += e * e;
      }
      dist[i * n + j] = dist[j * n + i] = std::sqrt(sum);
    }
  }
  return least_median_row(dist, n);
}

}  // namespace geoflow
