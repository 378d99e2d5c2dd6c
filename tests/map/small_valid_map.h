// A small map every check of the map loader accepts (two keyframes, points seen by both): the
// starting point of the hostile-map tests and of the map fuzz target's seed.
#pragma once

#include <cmath>
#include <memory>

#include "camera/rig.h"
#include "map/map.h"

namespace geoflow::test {

// Two keyframes of 6 keypoints and 3 points seen by both.
inline std::unique_ptr<Map> small_valid_map(const Rig& rig) {
  auto map = std::make_unique<Map>();
  map->set_rig(std::make_shared<const Rig>(rig));
  std::vector<KeyFrameId> ids;
  for (int k = 0; k < 2; ++k) {
    auto kf = std::make_unique<KeyFrame>();
    kf->t_ns = 1'000'000'000 + k * 100'000'000;
    kf->T_w_b = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * k, 0.0, 0.0));
    kf->cameras.resize(1);
    FeatureSet& f = kf->cameras[0].features;
    f.levels = 8;
    f.scale_factor = 1.2f;
    f.image_width = 752;
    f.image_height = 480;
    f.descriptors = cv::Mat(6, 32, CV_8U, cv::Scalar(k + 1));
    for (int i = 0; i < 6; ++i) {
      Keypoint kp;
      kp.uv = Eigen::Vector2f(100.0f + 50.0f * i, 200.0f);
      kp.octave = i % 3;
      kp.scale = std::pow(1.2f, static_cast<float>(kp.octave));
      f.keypoints.push_back(kp);
    }
    kf->cameras[0].resize_associations();
    kf->cameras[0].depth[0] = 2.5f;
    ids.push_back(map->add_keyframe(std::move(kf)));
  }
  for (int p = 0; p < 3; ++p) {
    auto point = std::make_unique<MapPoint>();
    point->P_w = Eigen::Vector3d(p, 1.0, 5.0);
    const MapPointId pid = map->add_point(std::move(point));
    for (KeyFrameId id : ids) map->add_observation(pid, id, 0, p);
    MapPoint* q = map->point(pid);
    q->descriptor = cv::Mat(1, 32, CV_8U, cv::Scalar(7));
    q->normal_w = Eigen::Vector3d(0.0, 0.0, 1.0);
    q->min_distance = 1.0;
    q->max_distance = 10.0;
  }
  return map;
}

}  // namespace geoflow::test
