#include "map/projection_search.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <opencv2/core.hpp>

namespace geoflow {

void restrict_to_predicted_octaves(const MapPoint& point, double range, const FeatureSet& frame,
                                   WindowQuery* window) {
  if (point.max_distance <= 0.0 || range <= 0.0 || frame.scale_factor <= 1.0f || frame.levels <= 1) return;
  const double level =
      std::ceil(std::log(point.max_distance / range) / std::log(static_cast<double>(frame.scale_factor)));
  const int predicted = std::clamp(static_cast<int>(level), 0, frame.levels - 1);
  window->min_octave = std::max(0, predicted - 1);
  window->max_octave = predicted + 1;
}

int search_by_projection(const Map& map, const Rig& rig, const FeatureFrontend& frontend,
                         const std::vector<const FeatureSet*>& cameras, const std::vector<MapPointId>& points,
                         const SE3& T_w_b, const ProjectionSearchOptions& options, std::vector<PointMatch>* matches) {
  const double min_view_cos = std::cos(options.max_view_angle_rad);
  WindowMatchOptions window_options;
  window_options.ratio = options.ratio;
  window_options.max_distance = options.max_distance;
  int added = 0;
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    const FeatureSet& frame = *cameras[k];
    if (frame.empty()) continue;
    std::set<int> used_keypoints;
    std::set<MapPointId> used_points;
    for (const PointMatch& m : *matches) {
      if (m.camera != static_cast<int>(k)) continue;
      used_keypoints.insert(m.keypoint);
      used_points.insert(m.point);
    }
    const Eigen::Vector3d centre = T_w_b * rig.T_b_c(k).translation();
    std::vector<WindowQuery> windows;
    std::vector<MapPointId> window_points;
    std::vector<cv::Mat> rows;
    for (MapPointId pid : points) {
      if (used_points.count(pid)) continue;
      const MapPoint* mp = map.point(pid);
      if (mp == nullptr || mp->bad || mp->descriptor.empty()) continue;
      const Eigen::Vector3d ray = mp->P_w - centre;
      const double range = ray.norm();
      if (!(range > 0.0)) continue;
      if (mp->normal_w.squaredNorm() > 0.0 && ray.dot(mp->normal_w) / range < min_view_cos) continue;
      if (mp->max_distance > 0.0 && (range < 0.8 * mp->min_distance || range > 1.2 * mp->max_distance)) continue;
      Eigen::Vector2d uv;
      if (!rig.project(k, T_w_b, mp->P_w, &uv) || !rig.model(k).in_image(uv)) continue;
      WindowQuery w;
      w.predicted_uv = uv.cast<float>();
      w.radius = static_cast<float>(options.radius_px);
      // The window is not widened with the level as in ORB-SLAM: after PnP + BA the prediction
      // is within a pixel or two, and wider windows only admitted more wrong matches in the
      // loop verifier (85 % vs 92 % kept by BA).
      restrict_to_predicted_octaves(*mp, range, frame, &w);
      windows.push_back(w);
      window_points.push_back(pid);
      rows.push_back(mp->descriptor);
    }
    if (rows.empty()) continue;
    cv::Mat descriptors;
    cv::vconcat(rows, descriptors);
    for (const Match& m : frontend.match_in_windows(descriptors, windows, frame, window_options)) {
      if (used_keypoints.count(m.train)) continue;
      used_keypoints.insert(m.train);
      matches->push_back({static_cast<int>(k), m.train, window_points[static_cast<std::size_t>(m.query)]});
      ++added;
    }
  }
  return added;
}

}  // namespace geoflow
