#include "tracking/stage2_tracker.h"

#include <cmath>
#include <random>

#include "common/error.h"

namespace geoflow {
namespace {

uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

}  // namespace

uint64_t mix_seed(uint64_t seed, uint64_t frame_index, uint64_t camera) {
  return splitmix64(splitmix64(splitmix64(seed) ^ frame_index) ^ camera);
}

Stage2Result check_tracks_2d(const CameraModel& model, const std::vector<Eigen::Vector2f>& uv_prev,
                             const std::vector<Eigen::Vector2f>& uv_cur,
                             const std::optional<Eigen::Matrix3d>& R_prev_cur,
                             const TrackingOptions& options, uint64_t seed) {
  if (uv_prev.size() != uv_cur.size()) throw Error("stage 2: track lists differ in length");
  const std::size_t n = uv_prev.size();
  Stage2Result result;
  result.inlier.assign(n, true);
  std::vector<Eigen::Vector3d> f1, f2;
  std::vector<std::size_t> index;
  f1.reserve(n);
  f2.reserve(n);
  index.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3d a, b;
    if (!model.unproject(uv_prev[i].cast<double>(), &a) ||
        !model.unproject(uv_cur[i].cast<double>(), &b)) {
      result.inlier[i] = false;
      ++result.num_outliers;
      continue;
    }
    f1.push_back(a);
    f2.push_back(b);
    index.push_back(i);
  }
  if (static_cast<int>(f1.size()) < options.stage2_min_tracks) return result;

  BearingRansacOptions ro;
  ro.threshold_rad = options.stage2_threshold_deg * kDegToRad;
  ro.max_iterations = options.stage2_max_iterations;
  ro.confidence = options.stage2_confidence;
  std::mt19937_64 rng(seed);
  const BearingRansacResult r =
      R_prev_cur ? ransac_translation_known_rotation(f1, f2, *R_prev_cur, ro, &rng,
                                                     options.stage2_min_tracks)
                 : ransac_essential_eight_point(f1, f2, ro, &rng, options.stage2_min_tracks);
  if (!r.estimated) return result;
  result.checked = true;
  result.used_rotation = R_prev_cur.has_value();
  for (std::size_t j = 0; j < index.size(); ++j) {
    if (!r.inlier[j]) {
      result.inlier[index[j]] = false;
      ++result.num_outliers;
    }
  }
  return result;
}

}  // namespace geoflow
