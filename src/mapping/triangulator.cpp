#include "mapping/triangulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>

#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "features/matcher.h"
#include "geometry/epipolar.h"
#include "mapping/match_refinement.h"

namespace geoflow {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Largest angle between two viewing rays in the world frame.
double max_ray_angle(const std::vector<SE3>& T_w_c, const std::vector<Eigen::Vector3d>& bearings) {
  double best = 0.0;
  for (std::size_t i = 0; i < T_w_c.size(); ++i) {
    const Eigen::Vector3d ri = T_w_c[i].rotation() * bearings[i];
    for (std::size_t j = i + 1; j < T_w_c.size(); ++j) {
      best = std::max(best, angle_between(ri, T_w_c[j].rotation() * bearings[j]));
    }
  }
  return best;
}

}  // namespace

void TriangulationStats::add(const TriangulationStats& o) {
  tracks_tried += o.tracks_tried;
  track_points += o.track_points;
  track_attached += o.track_attached;
  rejected_parallax += o.rejected_parallax;
  rejected_geometry += o.rejected_geometry;
  cross_camera_matches += o.cross_camera_matches;
  cross_camera_points += o.cross_camera_points;
  cross_camera_attached += o.cross_camera_attached;
  cross_camera_rotated_pairs += o.cross_camera_rotated_pairs;
  cross_camera_searched_points += o.cross_camera_searched_points;
  cross_camera_refined += o.cross_camera_refined;
  cross_camera_unrefined += o.cross_camera_unrefined;
  depth_points += o.depth_points;
}

Triangulator::Triangulator(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
                           const TriangulatorOptions& options)
    : rig_(std::move(rig)), frontend_(frontend), options_(options) {
  if (!rig_) throw Error("Triangulator: null rig");
  for (std::size_t i = 0; i < rig_->size(); ++i) {
    for (std::size_t j = i + 1; j < rig_->size(); ++j) {
      if (rig_->cameras_overlap(i, j) && rig_->cameras_overlap(j, i)) {
        overlapping_pairs_.emplace_back(static_cast<int>(i), static_cast<int>(j));
        const Eigen::Matrix3d R_ci_cj = rig_->T_ci_cj(i, j).rotation();
        const double axis_angle_deg = std::acos(std::clamp(R_ci_cj(2, 2), -1.0, 1.0)) / kDegToRad;
        const bool pinholes = rig_->model(i).type_name() == "pinhole-radtan" &&
                              rig_->model(j).type_name() == "pinhole-radtan";
        const bool rotated = pinholes && axis_angle_deg > options_.rotated_view_min_axis_angle_deg;
        pair_views_.push_back(rotated ? std::make_shared<const RotatedView>(rig_->model(i), rig_->model(j), R_ci_cj)
                                      : nullptr);
        pair_refined_.push_back(pinholes && !rotated && options_.match_refinement.enabled);
      }
    }
  }
}

bool Triangulator::reprojects(const KeyFrame& kf, int camera, int keypoint,
                              const Eigen::Vector3d& P_w) const {
  const std::size_t c = static_cast<std::size_t>(camera);
  const Keypoint& kp = kf.cameras[c].features.keypoints[static_cast<std::size_t>(keypoint)];
  const Eigen::Vector3d p_c = (kf.T_w_b * rig_->T_b_c(c)).inverse() * P_w;
  const double range = p_c.norm();
  if (!(range >= options_.min_range_m) || range > options_.max_range_m) return false;
  Eigen::Vector2d uv;
  if (!rig_->model(c).project(p_c, &uv)) return false;
  const double sigma = options_.sigma0_px * static_cast<double>(kp.scale);
  const double e2 = (uv - kp.uv.cast<double>()).squaredNorm() / (sigma * sigma);
  return e2 <= options_.max_reprojection_chi2;
}

MapPointId Triangulator::create_point(Map* map, KeyFrameId kf, const Eigen::Vector3d& P_w,
                                      const std::vector<PointObservation>& observations) const {
  auto point = std::make_unique<MapPoint>();
  point->P_w = P_w;
  point->first_keyframe = kf;
  point->observations = observations;
  return map->add_point(std::move(point));
}

std::vector<MapPointId> Triangulator::triangulate_tracks(Map* map, KeyFrameId kf_id,
                                                         const std::vector<KeyFrameId>& others,
                                                         TriangulationStats* stats) const {
  std::vector<MapPointId> created;
  TriangulationStats local;
  KeyFrame* kf = map->keyframe(kf_id);
  if (kf == nullptr || kf->bad) return created;

  // Track id -> its unassociated observations in the other keyframes, and a point it has.
  std::unordered_map<int64_t, std::vector<PointObservation>> free_observations;
  std::unordered_map<int64_t, MapPointId> track_point;
  std::set<KeyFrameId> visited{kf_id};
  for (KeyFrameId other : others) {
    if (!visited.insert(other).second) continue;
    const KeyFrame* o = map->keyframe(other);
    if (o == nullptr || o->bad) continue;
    for (int c = 0; c < static_cast<int>(o->cameras.size()); ++c) {
      const KeyFrameCamera& cam = o->cameras[static_cast<std::size_t>(c)];
      for (int i = 0; i < static_cast<int>(cam.track_ids.size()); ++i) {
        const int64_t tid = cam.track_ids[static_cast<std::size_t>(i)];
        if (tid < 0) continue;
        const MapPointId pid = cam.point_ids[static_cast<std::size_t>(i)];
        const MapPoint* p = pid == kNoMapPoint ? nullptr : map->point(pid);
        if (p != nullptr && !p->bad) {
          track_point.emplace(tid, pid);
        } else {
          free_observations[tid].push_back({other, c, i});
        }
      }
    }
  }

  TriangulationOptions topt;
  topt.min_parallax_rad = options_.min_parallax_deg * kDegToRad;
  topt.max_angular_error_rad = 0.05;  // loose: the pixel test below decides

  for (int c = 0; c < static_cast<int>(kf->cameras.size()); ++c) {
    for (int i = 0; i < static_cast<int>(kf->cameras[static_cast<std::size_t>(c)].size()); ++i) {
      const KeyFrameCamera& cam = kf->cameras[static_cast<std::size_t>(c)];
      const int64_t tid = cam.track_ids[static_cast<std::size_t>(i)];
      if (tid < 0 || cam.point_ids[static_cast<std::size_t>(i)] != kNoMapPoint) continue;
      ++local.tracks_tried;
      auto tp = track_point.find(tid);
      if (tp != track_point.end()) {
        const MapPoint* p = map->point(tp->second);
        if (p != nullptr && !p->bad && !p->seen_by(kf_id, c) &&
            reprojects(*kf, c, i, p->P_w)) {
          map->add_observation(tp->second, kf_id, c, i);
          ++local.track_attached;
        }
        continue;
      }
      auto fo = free_observations.find(tid);
      if (fo == free_observations.end()) continue;
      std::vector<PointObservation> views = fo->second;
      views.push_back({kf_id, c, i});

      // Triangulate; when some views fail the pixel test, retry once without them.
      for (int attempt = 0; attempt < 2; ++attempt) {
        std::vector<PointObservation> valid;
        std::vector<SE3> poses;
        std::vector<Eigen::Vector3d> bearings;
        for (const PointObservation& v : views) {
          const KeyFrame& k = *map->keyframe(v.keyframe);
          const std::size_t vc = static_cast<std::size_t>(v.camera);
          Eigen::Vector3d f;
          const Eigen::Vector2d uv =
              k.cameras[vc].features.keypoints[static_cast<std::size_t>(v.keypoint)].uv.cast<double>();
          if (!rig_->model(vc).unproject(uv, &f)) continue;  // leaves the track
          valid.push_back(v);
          poses.push_back(k.T_w_b * rig_->T_b_c(vc));
          bearings.push_back(f);
        }
        views = valid;
        if (views.size() < 2) break;
        // Rays too close to parallel (a static start, far points) wait for more motion.
        if (max_ray_angle(poses, bearings) < topt.min_parallax_rad) {
          ++local.rejected_parallax;
          break;
        }
        const TriangulationResult r = triangulate_bearings(poses, bearings, topt);
        if (r.status == TriangulationStatus::kLowParallax ||
            r.status == TriangulationStatus::kDegenerate) {
          ++local.rejected_parallax;  // more motion may make it triangulable later
          break;
        }
        const bool has_point = r.success || r.status == TriangulationStatus::kLargeError ||
                               r.status == TriangulationStatus::kBehindCamera;
        std::vector<PointObservation> good;
        std::set<KeyFrameId> distinct;
        if (has_point && r.point_w.allFinite()) {
          for (const PointObservation& v : views) {
            if (reprojects(*map->keyframe(v.keyframe), v.camera, v.keypoint, r.point_w)) {
              good.push_back(v);
              distinct.insert(v.keyframe);
            }
          }
        }
        if (r.success && good.size() == views.size()) {
          created.push_back(create_point(map, kf_id, r.point_w, views));
          ++local.track_points;
          break;
        }
        if (attempt == 0 && distinct.size() >= 2 && good.size() < views.size()) {
          views = good;
          continue;
        }
        ++local.rejected_geometry;
        break;
      }
    }
  }
  if (stats != nullptr) stats->add(local);
  return created;
}

bool Triangulator::refine_point(Map* map, MapPointId pid) const {
  MapPoint* p = map->point(pid);
  if (p == nullptr || p->bad || p->observations.size() < 2) return false;
  std::vector<SE3> poses;
  std::vector<Eigen::Vector3d> bearings;
  for (const PointObservation& o : p->observations) {
    const KeyFrame& kf = *map->keyframe(o.keyframe);
    const std::size_t c = static_cast<std::size_t>(o.camera);
    Eigen::Vector3d f;
    if (!rig_->model(c).unproject(kf.cameras[c].features.keypoints[static_cast<std::size_t>(o.keypoint)].uv.cast<double>(), &f)) {
      return false;
    }
    poses.push_back(kf.T_w_b * rig_->T_b_c(c));
    bearings.push_back(f);
  }
  TriangulationOptions topt;
  topt.max_angular_error_rad = 0.05;
  const TriangulationResult r = triangulate_bearings(poses, bearings, topt);
  if (!r.success) return false;
  for (const PointObservation& o : p->observations) {
    if (!reprojects(*map->keyframe(o.keyframe), o.camera, o.keypoint, r.point_w)) return false;
  }
  p->P_w = r.point_w;
  map->update_point_geometry(pid);
  return true;
}

void Triangulator::search_epipolar(Map* map, KeyFrameId kf_id, int ci, int cj, const RotatedView& view,
                                   const cv::Mat& image_i, const cv::Mat& image_j,
                                   const std::vector<Eigen::Vector3d>& bearings_i, std::vector<MapPointId>* created,
                                   TriangulationStats* stats) const {
  KeyFrame* kf = map->keyframe(kf_id);
  const KeyFrameCamera& A = kf->cameras[static_cast<std::size_t>(ci)];
  const CameraModel& model_j = rig_->model(static_cast<std::size_t>(cj));
  const SE3 T_ci_cj = rig_->T_ci_cj(static_cast<std::size_t>(ci), static_cast<std::size_t>(cj));
  const SE3 T_cj_ci = T_ci_cj.inverse();
  const Eigen::Vector3d& c_j = T_ci_cj.translation();
  const cv::Mat warped_j = view.warp(image_j);
  EpipolarSearchOptions search = options_.search;
  search.min_range_m = std::max(search.min_range_m, options_.min_range_m);
  search.max_range_m = std::min(search.max_range_m, options_.max_range_m);
  const double min_parallax = options_.min_cross_camera_parallax_deg * kDegToRad;
  for (int a = 0; a < static_cast<int>(A.size()); ++a) {
    if (A.point_ids[static_cast<std::size_t>(a)] != kNoMapPoint) continue;
    const Eigen::Vector3d& f = bearings_i[static_cast<std::size_t>(a)];
    if (f.squaredNorm() == 0.0) continue;
    const Eigen::Vector3d f_unit = f.normalized();
    // Only keypoints camera j can see at some range of the search.
    bool seen = false;
    for (double r : {search.min_range_m, 1.0, 3.0, search.max_range_m}) {
      Eigen::Vector2d uv;
      if (model_j.project(T_cj_ci * (r * f_unit), &uv) && model_j.in_image(uv)) seen = true;
    }
    if (!seen) continue;
    const Keypoint& kp = A.features.keypoints[static_cast<std::size_t>(a)];
    const std::optional<double> range =
        view.search_range(image_i, warped_j, kp.uv.cast<double>(), kp.scale, f_unit, c_j, search);
    if (!range) continue;
    const Eigen::Vector3d P_ci = *range * f_unit;
    Eigen::Vector2d uv_j;
    if (!model_j.project(T_cj_ci * P_ci, &uv_j) || !model_j.in_image(uv_j)) continue;
    if (angle_between(P_ci, P_ci - c_j) < min_parallax) {
      ++stats->rejected_parallax;
      continue;
    }
    const Eigen::Vector3d P_w = kf->T_w_b * (rig_->T_b_c(static_cast<std::size_t>(ci)) * P_ci);
    if (!reprojects(*kf, ci, a, P_w)) {
      ++stats->rejected_geometry;
      continue;
    }
    created->push_back(create_point(map, kf_id, P_w, {{kf_id, ci, a}}));
    ++stats->cross_camera_searched_points;
  }
}

std::vector<MapPointId> Triangulator::triangulate_across_cameras(Map* map, KeyFrameId kf_id,
                                                                 TriangulationStats* stats,
                                                                 const std::vector<cv::Mat>* images) const {
  std::vector<MapPointId> created;
  TriangulationStats local;
  KeyFrame* kf = map->keyframe(kf_id);
  if (kf == nullptr || kf->bad || overlapping_pairs_.empty()) return created;

  TriangulationOptions topt;
  topt.min_parallax_rad = options_.min_cross_camera_parallax_deg * kDegToRad;
  topt.max_angular_error_rad = 0.05;
  const double max_distance = options_.max_descriptor_distance > 0.0
                                  ? options_.max_descriptor_distance
                                  : (frontend_ != nullptr ? frontend_->distance_thresholds().strict : 50.0);
  const double epipolar = options_.epipolar_threshold_deg * kDegToRad;

  // Bearings of every keypoint (zero when the model cannot invert it).
  std::vector<std::vector<Eigen::Vector3d>> bearings(kf->cameras.size());
  for (std::size_t c = 0; c < kf->cameras.size(); ++c) {
    for (const Keypoint& kp : kf->cameras[c].features.keypoints) {
      Eigen::Vector3d f;
      if (!rig_->model(c).unproject(kp.uv.cast<double>(), &f)) f.setZero();
      bearings[c].push_back(f);
    }
  }

  for (std::size_t pair_index = 0; pair_index < overlapping_pairs_.size(); ++pair_index) {
    const auto [ci, cj] = overlapping_pairs_[pair_index];
    const KeyFrameCamera& A = kf->cameras[static_cast<std::size_t>(ci)];
    const KeyFrameCamera& B = kf->cameras[static_cast<std::size_t>(cj)];
    const int na = static_cast<int>(A.size()), nb = static_cast<int>(B.size());
    if (na == 0 || nb == 0 || A.features.descriptors.rows != na || B.features.descriptors.rows != nb) continue;
    // Camera j's descriptors: as detected, or re-described in camera i's geometry (see
    // RotatedView) for a pair far from parallel when the images are at hand.
    cv::Mat descriptors_b = B.features.descriptors;
    std::vector<bool> described_b;
    const RotatedView* view = pair_views_[pair_index].get();
    if (view != nullptr && images != nullptr && frontend_ != nullptr &&
        static_cast<std::size_t>(cj) < images->size() && !(*images)[static_cast<std::size_t>(cj)].empty()) {
      try {
        descriptors_b = view->describe(*frontend_, (*images)[static_cast<std::size_t>(cj)], B.features.keypoints,
                                       bearings[static_cast<std::size_t>(cj)], &described_b);
        ++local.cross_camera_rotated_pairs;
      } catch (const Error&) {
        descriptors_b = B.features.descriptors;  // the front-end cannot describe given keypoints
        described_b.clear();
      }
    }
    const cv::Mat D = distance_matrix(A.features.kind, A.features.descriptors, descriptors_b);
    const SE3 T_ci_cj = rig_->T_ci_cj(static_cast<std::size_t>(ci), static_cast<std::size_t>(cj));
    const std::vector<Eigen::Vector3d>& fa = bearings[static_cast<std::size_t>(ci)];
    const std::vector<Eigen::Vector3d>& fb = bearings[static_cast<std::size_t>(cj)];
    // Sub-pixel refinement of new points' matches on near-parallel pinhole pairs when the images
    // are given (see TriangulatorOptions::match_refinement).
    const bool refine = pair_refined_[pair_index] && images != nullptr &&
                        static_cast<std::size_t>(std::max(ci, cj)) < images->size() &&
                        !(*images)[static_cast<std::size_t>(ci)].empty() &&
                        !(*images)[static_cast<std::size_t>(cj)].empty();
    // The pair's images on the pyramid levels of the keypoints refined, made on first use.
    std::map<int, std::pair<cv::Mat, cv::Mat>> levels;
    const std::size_t camera_i = static_cast<std::size_t>(ci), camera_j = static_cast<std::size_t>(cj);
    const auto level_images = [&](int octave, float scale) -> const std::pair<cv::Mat, cv::Mat>& {
      auto it = levels.find(octave);
      if (it != levels.end()) return it->second;
      const cv::Mat& full_i = (*images)[camera_i];
      const cv::Mat& full_j = (*images)[camera_j];
      std::pair<cv::Mat, cv::Mat> level(full_i, full_j);
      if (scale > 1.0f) {
        const cv::Size size(static_cast<int>(std::lround(full_i.cols / scale)),
                            static_cast<int>(std::lround(full_i.rows / scale)));
        cv::resize(full_i, level.first, size, 0, 0, cv::INTER_AREA);
        cv::resize(full_j, level.second, size, 0, 0, cv::INTER_AREA);
      }
      return levels.emplace(octave, std::move(level)).first->second;
    };

    // Epipolar-feasible pairs within the distance bound, then best / second best per side.
    constexpr float kInf = std::numeric_limits<float>::infinity();
    std::vector<float> best_a(static_cast<std::size_t>(na), kInf), second_a(static_cast<std::size_t>(na), kInf);
    std::vector<float> best_b(static_cast<std::size_t>(nb), kInf), second_b(static_cast<std::size_t>(nb), kInf);
    std::vector<int> arg_a(static_cast<std::size_t>(na), -1), arg_b(static_cast<std::size_t>(nb), -1);
    for (int a = 0; a < na; ++a) {
      if (fa[static_cast<std::size_t>(a)].squaredNorm() == 0.0) continue;
      const float* row = D.ptr<float>(a);
      for (int b = 0; b < nb; ++b) {
        const float d = row[b];
        if (d > max_distance || fb[static_cast<std::size_t>(b)].squaredNorm() == 0.0) continue;
        if (!described_b.empty() && !described_b[static_cast<std::size_t>(b)]) continue;
        if (!epipolar_consistent(fa[static_cast<std::size_t>(a)], fb[static_cast<std::size_t>(b)], T_ci_cj, epipolar, true)) continue;
        auto update = [d](float* best, float* second, int* arg, int index) {
          if (d < *best) {
            *second = *best;
            *best = d;
            *arg = index;
          } else if (d < *second) {
            *second = d;
          }
        };
        update(&best_a[static_cast<std::size_t>(a)], &second_a[static_cast<std::size_t>(a)], &arg_a[static_cast<std::size_t>(a)], b);
        update(&best_b[static_cast<std::size_t>(b)], &second_b[static_cast<std::size_t>(b)], &arg_b[static_cast<std::size_t>(b)], a);
      }
    }
    for (int a = 0; a < na; ++a) {
      const int b = arg_a[static_cast<std::size_t>(a)];
      if (b < 0 || arg_b[static_cast<std::size_t>(b)] != a) continue;
      const auto ratio_ok = [&](float best, float second) {
        return !(options_.descriptor_ratio > 0.0 && options_.descriptor_ratio < 1.0) ||
               second == kInf || best < options_.descriptor_ratio * second;
      };
      if (!ratio_ok(best_a[static_cast<std::size_t>(a)], second_a[static_cast<std::size_t>(a)]) ||
          !ratio_ok(best_b[static_cast<std::size_t>(b)], second_b[static_cast<std::size_t>(b)])) {
        continue;
      }
      ++local.cross_camera_matches;
      // Re-read: earlier matches of this loop may have changed the associations.
      const MapPointId pa = kf->cameras[static_cast<std::size_t>(ci)].point_ids[static_cast<std::size_t>(a)];
      const MapPointId pb = kf->cameras[static_cast<std::size_t>(cj)].point_ids[static_cast<std::size_t>(b)];
      if (pa != kNoMapPoint && pb != kNoMapPoint) continue;
      if (pa != kNoMapPoint || pb != kNoMapPoint) {
        const MapPointId pid = pa != kNoMapPoint ? pa : pb;
        const int cam = pa != kNoMapPoint ? cj : ci;
        const int kp = pa != kNoMapPoint ? b : a;
        const MapPoint* p = map->point(pid);
        if (p != nullptr && !p->bad && !p->seen_by(kf_id, cam) &&
            reprojects(*kf, cam, kp, p->P_w)) {
          map->add_observation(pid, kf_id, cam, kp);
          ++local.cross_camera_attached;
        }
        continue;
      }
      const std::vector<SE3> poses{kf->T_w_b * rig_->T_b_c(static_cast<std::size_t>(ci)),
                                   kf->T_w_b * rig_->T_b_c(static_cast<std::size_t>(cj))};
      const auto count_failure = [&local](const TriangulationResult& failed) {
        ++(failed.status == TriangulationStatus::kLowParallax ? local.rejected_parallax : local.rejected_geometry);
      };
      TriangulationResult r = triangulate_bearings(
          poses, {fa[static_cast<std::size_t>(a)], fb[static_cast<std::size_t>(b)]}, topt);
      if (!r.success) {
        count_failure(r);
        continue;
      }
      if (refine) {
        // Camera j's keypoint moves to where camera i's patch aligns; a match that does not align
        // is not trusted with a metric point.
        Keypoint& kp_b = kf->cameras[static_cast<std::size_t>(cj)].features.keypoints[static_cast<std::size_t>(b)];
        const Keypoint& kp_a = A.features.keypoints[static_cast<std::size_t>(a)];
        const double range = (poses[0].inverse() * r.point_w).norm();
        const std::pair<cv::Mat, cv::Mat>& level = level_images(kp_a.octave, kp_a.scale);
        const std::optional<Eigen::Vector2d> uv = refine_match(
            rig_->model(static_cast<std::size_t>(ci)), rig_->model(static_cast<std::size_t>(cj)), T_ci_cj.inverse(),
            level.first, level.second, std::max(1.0f, kp_a.scale), kp_a.uv.cast<double>(), kp_b.uv.cast<double>(), range,
            options_.match_refinement);
        Eigen::Vector3d f;
        if (!uv || !rig_->model(static_cast<std::size_t>(cj)).unproject(*uv, &f)) {
          ++local.cross_camera_unrefined;
          continue;
        }
        r = triangulate_bearings(poses, {fa[static_cast<std::size_t>(a)], f}, topt);
        if (!r.success) {
          count_failure(r);
          continue;
        }
        kp_b.uv = uv->cast<float>();
        ++local.cross_camera_refined;
      }
      if (!reprojects(*kf, ci, a, r.point_w) || !reprojects(*kf, cj, b, r.point_w)) {
        ++local.rejected_geometry;
        continue;
      }
      created.push_back(create_point(map, kf_id, r.point_w, {{kf_id, ci, a}, {kf_id, cj, b}}));
      ++local.cross_camera_points;
    }
    if (!described_b.empty() && options_.epipolar_search && static_cast<std::size_t>(ci) < images->size() &&
        !(*images)[static_cast<std::size_t>(ci)].empty()) {
      search_epipolar(map, kf_id, ci, cj, *view, (*images)[static_cast<std::size_t>(ci)],
                      (*images)[static_cast<std::size_t>(cj)], fa, &created, &local);
    }
  }
  if (stats != nullptr) stats->add(local);
  return created;
}

std::vector<MapPointId> Triangulator::points_from_depth(Map* map, KeyFrameId kf_id,
                                                        TriangulationStats* stats) const {
  std::vector<MapPointId> created;
  KeyFrame* kf = map->keyframe(kf_id);
  if (kf == nullptr || kf->bad) return created;
  int count = 0;
  for (int c = 0; c < static_cast<int>(kf->cameras.size()); ++c) {
    const std::size_t cc = static_cast<std::size_t>(c);
    const SE3 T_w_c = kf->T_w_b * rig_->T_b_c(cc);
    for (int i = 0; i < static_cast<int>(kf->cameras[cc].size()); ++i) {
      const KeyFrameCamera& cam = kf->cameras[cc];
      const double d = cam.depth[static_cast<std::size_t>(i)];
      if (cam.point_ids[static_cast<std::size_t>(i)] != kNoMapPoint) continue;
      if (!(d >= options_.min_depth_m && d <= options_.max_depth_m)) continue;
      Eigen::Vector3d f;
      if (!rig_->model(cc).unproject(cam.features.keypoints[static_cast<std::size_t>(i)].uv.cast<double>(), &f) ||
          f.z() <= 1e-6) {
        continue;
      }
      const Eigen::Vector3d P_w = T_w_c * (f * (d / f.z()));
      created.push_back(create_point(map, kf_id, P_w, {{kf_id, c, i}}));
      ++count;
    }
  }
  if (stats != nullptr) stats->depth_points += count;
  return created;
}

}  // namespace geoflow
