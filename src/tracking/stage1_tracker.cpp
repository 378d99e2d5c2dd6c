#include "tracking/stage1_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "common/error.h"
#include "geometry/epipolar.h"

namespace geoflow {
namespace {

bool in_mask(const cv::Mat& mask, const Eigen::Vector2d& uv) {
  const long u = std::lround(uv.x()), v = std::lround(uv.y());
  if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows) return false;
  return mask.at<uint8_t>(static_cast<int>(v), static_cast<int>(u)) != 0;
}

}  // namespace

void guided_flow_seeds(const Rig& rig, std::size_t camera, const SE3& T_w_b_pred,
                       const LocalMap& local, const std::vector<MapPointId>& point_ids,
                       const std::vector<Eigen::Vector2f>& fallback,
                       std::vector<Eigen::Vector2f>* seeds, std::vector<uint8_t>* guided,
                       std::vector<Eigen::Vector2f>* predicted) {
  if (point_ids.size() != fallback.size())
    throw Error("stage 1: point ids and seeds differ in length");
  const std::size_t n = fallback.size();
  *seeds = fallback;
  guided->assign(n, 0);
  predicted->assign(n, Eigen::Vector2f::Zero());
  const CameraModel& model = rig.model(camera);
  for (std::size_t i = 0; i < n; ++i) {
    if (point_ids[i] == kNoMapPoint) continue;
    const LocalMapPoint* p = local.find(point_ids[i]);
    if (p == nullptr) continue;
    Eigen::Vector2d uv;
    if (!rig.project(camera, T_w_b_pred, p->P_w, &uv) || !model.in_image(uv)) continue;
    (*seeds)[i] = uv.cast<float>();
    (*predicted)[i] = uv.cast<float>();
    (*guided)[i] = 1;
  }
}

std::vector<Eigen::Vector2f> rotation_compensated_seeds(
    const CameraModel& model, const Eigen::Matrix3d& R_cur_prev,
    const std::vector<Eigen::Vector2f>& uv_prev) {
  std::vector<Eigen::Vector2f> seeds = uv_prev;
  for (std::size_t i = 0; i < uv_prev.size(); ++i) {
    Eigen::Vector3d f;
    Eigen::Vector2d uv;
    if (model.unproject(uv_prev[i].cast<double>(), &f) && model.project(R_cur_prev * f, &uv) &&
        model.in_image(uv)) {
      seeds[i] = uv.cast<float>();
    }
  }
  return seeds;
}

bool within_search_radius(const Eigen::Vector2f& result, const Eigen::Vector2f& predicted,
                          double radius_px) {
  return (result - predicted).cast<double>().squaredNorm() <= radius_px * radius_px;
}

std::vector<ProjectedPoint> project_local_points(const Rig& rig, std::size_t camera,
                                                 const SE3& T_w_b_pred, const LocalMap& local,
                                                 const std::vector<MapPointId>& tracked,
                                                 const cv::Mat& valid_mask) {
  std::vector<ProjectedPoint> out;
  const SE3 T_w_c = T_w_b_pred * rig.T_b_c(camera);
  const Eigen::Vector3d centre = T_w_c.translation();
  const std::vector<LocalMapPoint>& points = local.points();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const LocalMapPoint& p = points[i];
    if (std::binary_search(tracked.begin(), tracked.end(), p.id)) continue;
    const Eigen::Vector3d ray = p.P_w - centre;
    const double dist = ray.norm();
    if (!(dist > 1e-9)) continue;
    if (p.max_distance > 0.0 && (dist < 0.8 * p.min_distance || dist > 1.2 * p.max_distance))
      continue;
    if (p.normal_w.squaredNorm() > 0.5 && ray.dot(p.normal_w) < 0.5 * dist * p.normal_w.norm())
      continue;
    Eigen::Vector2d uv;
    if (!rig.project(camera, T_w_b_pred, p.P_w, &uv) || !in_mask(valid_mask, uv)) continue;
    out.push_back({static_cast<int>(i), uv.cast<float>()});
  }
  return out;
}

std::vector<std::pair<int, int>> reattach_by_descriptor(
    const FeatureFrontend& frontend, const LocalMap& local,
    const std::vector<ProjectedPoint>& projected, const FeatureSet& detections, double radius_px,
    double max_distance, double ratio) {
  std::vector<std::pair<int, int>> out;
  if (projected.empty() || detections.empty()) return out;
  std::vector<int> rows;  // index into projected for each query row
  cv::Mat query;
  std::vector<WindowQuery> windows;
  for (std::size_t i = 0; i < projected.size(); ++i) {
    const LocalMapPoint& p = local.points()[projected[i].local_index];
    if (p.descriptor.empty() || p.descriptor.type() != detections.descriptors.type() ||
        p.descriptor.cols != detections.descriptors.cols) {
      continue;
    }
    query.push_back(p.descriptor.row(0));
    WindowQuery w;
    w.predicted_uv = projected[i].uv;
    w.radius = static_cast<float>(radius_px);
    windows.push_back(w);
    rows.push_back(static_cast<int>(i));
  }
  if (rows.empty()) return out;
  WindowMatchOptions wo;
  wo.ratio = ratio;
  wo.max_distance = max_distance;
  wo.unique_train = true;
  for (const Match& m : frontend.match_in_windows(query, windows, detections, wo)) {
    out.emplace_back(rows[m.query], m.train);
  }
  return out;
}

std::vector<int> cross_view_epipolar_check(const Rig& rig,
                                           const std::vector<CrossViewObservation>& observations,
                                           double threshold_rad) {
  std::vector<int> rejected;
  std::vector<Eigen::Vector3d> bearing(observations.size());
  std::map<MapPointId, std::vector<int>> by_point;  // id order: deterministic
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const CrossViewObservation& o = observations[i];
    if (o.camera < 0 || o.camera >= static_cast<int>(rig.size())) {
      throw Error("cross-view check: camera index out of range");
    }
    if (!rig.model(o.camera).unproject(o.uv, &bearing[i])) {
      rejected.push_back(static_cast<int>(i));
      continue;
    }
    by_point[o.point].push_back(static_cast<int>(i));
  }
  for (auto& [id, obs] : by_point) {
    (void)id;
    while (obs.size() >= 2) {
      std::vector<int> bad(obs.size(), 0);
      bool any = false;
      for (std::size_t a = 0; a < obs.size(); ++a) {
        for (std::size_t b = a + 1; b < obs.size(); ++b) {
          const CrossViewObservation& oa = observations[obs[a]];
          const CrossViewObservation& ob = observations[obs[b]];
          if (oa.camera == ob.camera) {  // the same point twice in one image: one is wrong
            ++bad[a];
            ++bad[b];
            any = true;
            continue;
          }
          const SE3 T = rig.T_ci_cj(oa.camera, ob.camera);
          if (!epipolar_consistent(bearing[obs[a]], bearing[obs[b]], T, threshold_rad, true)) {
            ++bad[a];
            ++bad[b];
            any = true;
          }
        }
      }
      if (!any) break;
      std::size_t worst = 0;
      for (std::size_t a = 1; a < obs.size(); ++a) {
        const CrossViewObservation& oa = observations[obs[a]];
        const CrossViewObservation& ow = observations[obs[worst]];
        if (bad[a] > bad[worst] ||
            (bad[a] == bad[worst] &&
             (oa.prediction_error_px > ow.prediction_error_px ||
              (oa.prediction_error_px == ow.prediction_error_px && oa.camera > ow.camera)))) {
          worst = a;
        }
      }
      rejected.push_back(obs[worst]);
      obs.erase(obs.begin() + static_cast<std::ptrdiff_t>(worst));
    }
  }
  std::sort(rejected.begin(), rejected.end());
  return rejected;
}

BaOptions motion_ba_options(const TrackingOptions& options, double scale_factor) {
  BaOptions o;
  o.sigma0_px = 1.0;
  o.scale_factor = scale_factor > 0.0 ? scale_factor : 1.2;
  // Rejection at the pixel threshold (whitened at octave 0); the 3-dof (depth) test at the
  // same quantile scaled like the backend's defaults.
  o.outlier_chi2_2dof = options.reprojection_threshold_px * options.reprojection_threshold_px;
  o.outlier_chi2_3dof = o.outlier_chi2_2dof * 12.838 / 10.597;
  o.rounds = options.motion_ba_rounds;
  o.max_iterations = options.motion_ba_iterations;
  o.max_solver_time_s = options.motion_ba_max_time_s > 0.0 ? options.motion_ba_max_time_s
                                                           : std::numeric_limits<double>::max();
  o.gravity_w = Eigen::Vector3d(0.0, 0.0, -options.gravity_magnitude);
  return o;
}

}  // namespace geoflow
