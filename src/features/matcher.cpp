#include "features/matcher.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "common/error.h"
#include "features/popcount_clones.h"

namespace geoflow {
namespace {

// Hamming distances from the 32-byte row `a` to every row of `b`.
GEOFLOW_POPCNT_CLONES void hamming_row(const uint8_t* a, const cv::Mat& b, float* out) {
  uint64_t x[4];
  std::memcpy(x, a, 32);
  for (int j = 0; j < b.rows; ++j) {
    uint64_t y[4];
    std::memcpy(y, b.ptr<uint8_t>(j), 32);
    out[j] =
        static_cast<float>(__builtin_popcountll(x[0] ^ y[0]) + __builtin_popcountll(x[1] ^ y[1]) +
                           __builtin_popcountll(x[2] ^ y[2]) + __builtin_popcountll(x[3] ^ y[3]));
  }
}

}  // namespace

GEOFLOW_POPCNT_CLONES int hamming_distance(const uint8_t* a, const uint8_t* b, int bytes) {
  int bits = 0;
  int i = 0;
  // memcpy keeps the 8-byte loads legal for any alignment; compilers turn it into one load.
  for (; i + 8 <= bytes; i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    bits += __builtin_popcountll(x ^ y);
  }
  for (; i < bytes; ++i) bits += __builtin_popcount(static_cast<unsigned>(a[i] ^ b[i]));
  return bits;
}

void check_descriptors(DescriptorKind kind, const cv::Mat& descriptors, const char* what) {
  if (descriptors.empty()) return;
  if (descriptors.channels() != 1) {
    throw Error(std::string(what) + ": descriptors must have one channel");
  }
  if (kind == DescriptorKind::kBinary256) {
    if (descriptors.depth() != CV_8U) {
      throw Error(std::string(what) + ": binary descriptors must be CV_8U");
    }
    if (descriptors.cols != 32) {
      throw Error(std::string(what) + ": binary256 descriptors must be 32 bytes per row, got " +
                  std::to_string(descriptors.cols));
    }
  } else if (descriptors.depth() != CV_32F) {
    throw Error(std::string(what) + ": float descriptors must be CV_32F");
  }
}

double descriptor_distance(DescriptorKind kind, const cv::Mat& a_row, const cv::Mat& b_row) {
  if (a_row.rows != 1 || b_row.rows != 1 || a_row.cols != b_row.cols ||
      a_row.type() != b_row.type()) {
    throw Error("descriptor_distance: expected two single rows of the same type and length");
  }
  if (kind == DescriptorKind::kBinary256) {
    if (a_row.depth() != CV_8U) throw Error("descriptor_distance: binary rows must be CV_8U");
    return hamming_distance(a_row.ptr<uint8_t>(0), b_row.ptr<uint8_t>(0),
                            a_row.cols * a_row.channels());
  }
  if (a_row.depth() != CV_32F) throw Error("descriptor_distance: float rows must be CV_32F");
  const float* a = a_row.ptr<float>(0);
  const float* b = b_row.ptr<float>(0);
  double sum = 0.0;
  for (int i = 0; i < a_row.cols * a_row.channels(); ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    sum += d * d;
  }
  return std::sqrt(sum);
}

cv::Mat distance_matrix(DescriptorKind kind, const cv::Mat& a, const cv::Mat& b) {
  check_descriptors(kind, a, "distance_matrix (a)");
  check_descriptors(kind, b, "distance_matrix (b)");
  cv::Mat d(a.rows, b.rows, CV_32F);
  if (a.empty() || b.empty()) return d;
  if (a.cols != b.cols) throw Error("distance_matrix: descriptor lengths differ");
  if (kind == DescriptorKind::kBinary256) {
    for (int i = 0; i < a.rows; ++i) hamming_row(a.ptr<uint8_t>(i), b, d.ptr<float>(i));
    return d;
  }
  // |a - b|^2 = |a|^2 + |b|^2 - 2 a.b, with the products done by one matrix multiply.
  cv::gemm(a, b, -2.0, cv::noArray(), 0.0, d, cv::GEMM_2_T);
  std::vector<float> nb(static_cast<std::size_t>(b.rows));
  for (int j = 0; j < b.rows; ++j)
    nb[static_cast<std::size_t>(j)] = static_cast<float>(b.row(j).dot(b.row(j)));
  for (int i = 0; i < a.rows; ++i) {
    const float na = static_cast<float>(a.row(i).dot(a.row(i)));
    float* di = d.ptr<float>(i);
    for (int j = 0; j < b.rows; ++j) {
      di[j] = std::sqrt(std::max(0.0f, di[j] + na + nb[static_cast<std::size_t>(j)]));
    }
  }
  return d;
}

namespace {

bool ratio_enabled(double ratio) { return ratio > 0.0 && ratio < 1.0; }

void check_same_kind(const FeatureSet& a, const FeatureSet& b, const char* what) {
  if (a.kind != b.kind) {
    throw Error(std::string(what) + ": cannot match " + descriptor_kind_name(a.kind) +
                " descriptors against " + descriptor_kind_name(b.kind));
  }
  if (a.descriptors.rows != static_cast<int>(a.keypoints.size()) ||
      b.descriptors.rows != static_cast<int>(b.keypoints.size())) {
    throw Error(std::string(what) + ": descriptor rows differ from the keypoint count");
  }
}

}  // namespace

std::vector<Match> match_brute_force(const FeatureSet& a, const FeatureSet& b,
                                     const MatchOptions& options) {
  check_same_kind(a, b, "match_brute_force");
  std::vector<Match> matches;
  if (a.empty() || b.empty()) return matches;
  const cv::Mat d = distance_matrix(a.kind, a.descriptors, b.descriptors);

  std::vector<int> best_query_of_train;
  if (options.cross_check) {
    best_query_of_train.assign(static_cast<std::size_t>(d.cols), -1);
    std::vector<float> best(static_cast<std::size_t>(d.cols),
                            std::numeric_limits<float>::infinity());
    for (int i = 0; i < d.rows; ++i) {
      const float* di = d.ptr<float>(i);
      for (int j = 0; j < d.cols; ++j) {
        if (di[j] < best[static_cast<std::size_t>(j)]) {
          best[static_cast<std::size_t>(j)] = di[j];
          best_query_of_train[static_cast<std::size_t>(j)] = i;
        }
      }
    }
  }

  for (int i = 0; i < d.rows; ++i) {
    const float* di = d.ptr<float>(i);
    float best = std::numeric_limits<float>::infinity(), second = best;
    int best_j = -1;
    for (int j = 0; j < d.cols; ++j) {
      if (di[j] < best) {
        second = best;
        best = di[j];
        best_j = j;
      } else if (di[j] < second) {
        second = di[j];
      }
    }
    if (best_j < 0 || best > options.max_distance) continue;
    if (ratio_enabled(options.ratio) && !(best < options.ratio * second)) continue;
    if (options.cross_check && best_query_of_train[static_cast<std::size_t>(best_j)] != i) continue;
    matches.push_back({i, best_j, best});
  }
  if (options.check_orientation) {
    matches = filter_by_orientation(a, b, matches, options.orientation_bins);
  }
  return matches;
}

std::vector<Match> match_in_windows(DescriptorKind kind, const cv::Mat& query_descriptors,
                                    const std::vector<WindowQuery>& windows,
                                    const FeatureSet& train, const WindowMatchOptions& options,
                                    const KeypointGrid* grid) {
  if (train.kind != kind) {
    throw Error(std::string("match_in_windows: cannot match ") + descriptor_kind_name(kind) +
                " queries against " + descriptor_kind_name(train.kind) + " features");
  }
  if (query_descriptors.rows != static_cast<int>(windows.size())) {
    throw Error("match_in_windows: " + std::to_string(windows.size()) + " windows but " +
                std::to_string(query_descriptors.rows) + " query descriptors");
  }
  if (train.descriptors.rows != static_cast<int>(train.keypoints.size())) {
    throw Error("match_in_windows: train descriptor rows differ from the keypoint count");
  }
  check_descriptors(kind, query_descriptors, "match_in_windows (query)");
  check_descriptors(kind, train.descriptors, "match_in_windows (train)");
  if (!query_descriptors.empty() && !train.descriptors.empty() &&
      query_descriptors.cols != train.descriptors.cols) {
    throw Error("match_in_windows: query and train descriptor lengths differ");
  }
  KeypointGrid local_grid;
  if (grid == nullptr) {
    local_grid = KeypointGrid(train.keypoints, train.image_width, train.image_height);
    grid = &local_grid;
  } else if (grid->size() != train.keypoints.size()) {
    throw Error("match_in_windows: the grid does not index the train keypoints");
  }

  std::vector<Match> matches;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const WindowQuery& w = windows[i];
    const std::vector<int> candidates =
        grid->query(w.predicted_uv, w.radius, w.min_octave, w.max_octave);
    const cv::Mat q = query_descriptors.row(static_cast<int>(i));
    float best = std::numeric_limits<float>::infinity(), second = best;
    int best_j = -1;
    for (int j : candidates) {
      const float dist = static_cast<float>(descriptor_distance(kind, q, train.descriptors.row(j)));
      if (dist < best) {
        second = best;
        best = dist;
        best_j = j;
      } else if (dist < second) {
        second = dist;
      }
    }
    if (best_j < 0 || best > options.max_distance) continue;
    if (ratio_enabled(options.ratio) && !(best < options.ratio * second)) continue;
    matches.push_back({static_cast<int>(i), best_j, best});
  }

  if (options.unique_train) {
    // The closest query keeps each train keypoint; ties go to the lower query index.
    std::vector<int> owner(train.keypoints.size(), -1);
    for (std::size_t m = 0; m < matches.size(); ++m) {
      int& o = owner[static_cast<std::size_t>(matches[m].train)];
      if (o < 0 || matches[m].distance < matches[static_cast<std::size_t>(o)].distance) {
        o = static_cast<int>(m);
      }
    }
    std::vector<Match> unique;
    for (std::size_t m = 0; m < matches.size(); ++m) {
      if (owner[static_cast<std::size_t>(matches[m].train)] == static_cast<int>(m)) {
        unique.push_back(matches[m]);
      }
    }
    matches.swap(unique);
  }
  return matches;
}

std::vector<Match> filter_by_orientation(const FeatureSet& a, const FeatureSet& b,
                                         const std::vector<Match>& matches, int bins) {
  if (bins < 1) throw Error("filter_by_orientation: bins must be >= 1");
  auto angles_of = [&](const Match& m, float* da) {
    const float a1 = a.keypoints.at(static_cast<std::size_t>(m.query)).angle;
    const float a2 = b.keypoints.at(static_cast<std::size_t>(m.train)).angle;
    if (a1 < 0.0f || a2 < 0.0f) return false;
    float diff = a2 - a1;
    while (diff < 0.0f) diff += 360.0f;
    while (diff >= 360.0f) diff -= 360.0f;
    *da = diff;
    return true;
  };
  std::vector<int> bin_of(matches.size(), -1);
  std::vector<int> count(static_cast<std::size_t>(bins), 0);
  bool any_angle = false;
  for (std::size_t m = 0; m < matches.size(); ++m) {
    float diff;
    if (!angles_of(matches[m], &diff)) continue;
    any_angle = true;
    const int bin = std::min(bins - 1, static_cast<int>(diff * bins / 360.0f));
    bin_of[m] = bin;
    ++count[static_cast<std::size_t>(bin)];
  }
  if (!any_angle) return matches;

  // The three fullest bins, in order; ties go to the lower bin.
  std::array<int, 3> top = {-1, -1, -1};
  for (int bin = 0; bin < bins; ++bin) {
    const int c = count[static_cast<std::size_t>(bin)];
    for (int t = 0; t < 3; ++t) {
      if (top[t] < 0 || c > count[static_cast<std::size_t>(top[t])]) {
        for (int s = 2; s > t; --s) top[s] = top[s - 1];
        top[t] = bin;
        break;
      }
    }
  }
  const int full = count[static_cast<std::size_t>(top[0])];
  std::vector<bool> keep_bin(static_cast<std::size_t>(bins), false);
  keep_bin[static_cast<std::size_t>(top[0])] = true;
  for (int t = 1; t < 3; ++t) {
    if (top[t] >= 0 && 10 * count[static_cast<std::size_t>(top[t])] >= full) {
      keep_bin[static_cast<std::size_t>(top[t])] = true;
    }
  }
  std::vector<Match> kept;
  for (std::size_t m = 0; m < matches.size(); ++m) {
    if (bin_of[m] >= 0 && keep_bin[static_cast<std::size_t>(bin_of[m])]) kept.push_back(matches[m]);
  }
  return kept;
}

}  // namespace geoflow
