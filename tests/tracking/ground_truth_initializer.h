// Tracker tests' stand-in for the mapper's initialisation: the map built from the simulator's
// ground truth on one frame (shared by tracker_test.cpp and tracker_recovery_test.cpp).
#pragma once

#include <memory>

#include "features/orb/orb_frontend.h"
#include "map/map.h"
#include "tracking/sim_scene.h"
#include "tracking/tracker_initializer.h"

namespace geoflow::test {

// Builds the map from ground truth on one frame: a keyframe at the true pose and a map point
// at the ray-cast surface point of every keypoint (with ORB descriptors).
class GroundTruthInitializer : public TrackerInitializer {
 public:
  GroundTruthInitializer(const test::SimScene& scene, std::size_t at_frame, bool imu_initialized,
                         const Eigen::Vector3d& velocity_error = Eigen::Vector3d::Zero())
      : scene_(scene),
        at_frame_(at_frame),
        imu_initialized_(imu_initialized),
        velocity_error_(velocity_error) {}

  int link_every = 1;  // keypoint j gets its map point when j % link_every == 0 (others stay 2D)
  int corrupt_every = 0;  // > 0: the point of every such keypoint is moved 30 cm sideways
  ImuBias bias;        // the bias estimate handed to the tracker

  bool initialize(const MultiFrame& input, Frame* frame, Map* map, bool* imu_initialized) override {
    ++calls;
    if (input.index < at_frame_) return false;
    const std::size_t i = input.index;
    auto kf = std::make_unique<KeyFrame>();
    kf->t_ns = frame->t_ns;
    kf->T_w_b = scene_.pose(i);
    kf->v_w = scene_.velocity(i) + velocity_error_;
    kf->bias = bias;
    for (std::size_t k = 0; k < frame->cameras.size(); ++k) {
      FrameCamera& c = frame->cameras[k];
      KeyFrameCamera kc;
      kc.features.keypoints = c.keypoints;
      orb_.describe(c.image, &kc.features.keypoints, &kc.features.descriptors);
      kc.features.image_width = c.image.cols;
      kc.features.image_height = c.image.rows;
      kc.features.levels = 8;
      kc.features.scale_factor = 1.2f;
      kc.track_ids = c.track_ids;
      kc.point_ids.assign(c.size(), kNoMapPoint);
      for (std::size_t j = 0; j < c.size(); ++j) {
        if (j % link_every != 0) continue;
        auto p = std::make_unique<MapPoint>();
        if (!scene_.surface_point(i, k, c.keypoints[j].uv.cast<double>(), &p->P_w)) continue;
        if (corrupt_every > 0 && j % corrupt_every == 0) {
          const Eigen::Vector3d ray = p->P_w - (kf->T_w_b * scene_.rig().T_b_c(k)).translation();
          p->P_w += 0.3 * ray.cross(Eigen::Vector3d::UnitZ() + 0.3 * Eigen::Vector3d::UnitX()).normalized();
        }
        kc.point_ids[j] = map->add_point(std::move(p));
      }
      c.point_ids = kc.point_ids;
      kf->cameras.push_back(std::move(kc));
    }
    frame->T_w_b = kf->T_w_b;
    frame->v_w = kf->v_w;
    frame->bias = bias;
    frame->reference_keyframe = map->add_keyframe(std::move(kf));
    *imu_initialized = imu_initialized_;
    return true;
  }
  void reset() override { ++resets; }

  int calls = 0;
  int resets = 0;

 private:
  const test::SimScene& scene_;
  std::size_t at_frame_;
  bool imu_initialized_;
  Eigen::Vector3d velocity_error_;
  OrbFrontend orb_;
};

}  // namespace geoflow::test
