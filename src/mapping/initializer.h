// Builds the first map. Metric rigs (overlapping cameras) and RGB-D start from one frame
// (cross-camera triangulation / depth); other rigs and mono need motion: a two-view relative
// pose on bearings (gyro rotation as prior with an IMU) up to scale, then triangulation.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera/rig.h"
#include "features/frontend.h"
#include "imu/imu_types.h"
#include "imu/preintegration.h"
#include "map/frame.h"
#include "map/map.h"
#include "mapping/keyframe_builder.h"
#include "mapping/triangulator.h"
#include "mapping/two_view.h"

namespace geoflow {

// Why motion initialisation and how: the two-view relative pose on bearings works for every
// camera model and needs no stationary start; the gyroscope (when there is an IMU) gives the
// rotation, which makes the translation a robust 2-point problem even on planar scenes. The
// scale stays arbitrary (median depth = initial_median_depth_m) until the local mapper's
// visual-inertial initialisation makes the map metric and gravity-aligned.
struct InitializerOptions {
  bool use_imu = true;
  ImuNoise imu_noise;

  // Metric from one frame: this many points from overlapping cameras and depth.
  bool allow_metric = true;
  int min_metric_points = 50;

  // Motion: correspondences by track id between the reference frame and the current one.
  int min_tracks = 50;                  // in the best camera; fewer: a new reference
  double min_median_parallax_deg = 1.5; // rotation-compensated median ray angle needed
  double max_reference_age_s = 2.0;     // a reference older than this is replaced
  double min_inlier_ratio = 0.6;
  int min_points = 50;                  // triangulated (all cameras) for success
  double initial_median_depth_m = 2.0;  // scale of the up-to-scale map
  RelativePoseOptions relative_pose;
  // Motion init needs no more than this difference between the reference and gyro rotation.
  double max_rotation_disagreement_deg = 5.0;

  TriangulatorOptions triangulation;
  KeyFrameBuilderOptions builder;
};

struct InitializationResult {
  bool initialized = false;
  bool metric = false;                 // the map has metric scale
  std::string status;                  // what happened with this frame
  std::vector<KeyFrameId> keyframes;   // in the map, time order; the last one is this frame's
  int num_points = 0;
  SE3 T_w_b;                           // this frame's pose in the new map
};

class Initializer {
 public:
  // frontend may be nullptr (keyframes then carry only the frames' descriptors). Throws Error
  // for a null rig.
  Initializer(std::shared_ptr<const Rig> rig, const FeatureFrontend* frontend,
              const InitializerOptions& options = InitializerOptions());

  // Feed every tracked frame in order, with the IMU samples since the previous frame (may be
  // empty). On success the map (which should be empty) holds the first keyframe(s) and points;
  // the world frame is the first keyframe's body frame. The caller then hands the last
  // keyframe to the local mapper and continues tracking against the map.
  InitializationResult add_frame(const Frame& frame, const ImuSamples& imu_since_previous, Map* map);

  // Forgets the reference frame and the IMU buffer.
  void reset();

  bool metric_capable() const { return triangulator_.has_overlap(); }

 private:
  bool try_metric(const Frame& frame, Map* map, InitializationResult* result) const;
  bool try_motion(const Frame& frame, Map* map, InitializationResult* result);
  std::optional<PreintegratedImu> preintegrate(int64_t t0, int64_t t1) const;

  std::shared_ptr<const Rig> rig_;
  const FeatureFrontend* frontend_;
  InitializerOptions options_;
  KeyFrameBuilder builder_;
  Triangulator triangulator_;
  std::optional<Frame> reference_;
  ImuSamples imu_;                      // since the reference frame (and a little before)
  ImuBias gyro_bias_;                   // from a stationary start, when one was seen
  bool stationary_checked_ = false;
};

// Copies the keyframes (in id order, chained) and points of `source` into `target`, with fresh
// ids and all observation links; returns the new keyframe ids.
std::vector<KeyFrameId> copy_map_into(const Map& source, Map* target);

}  // namespace geoflow
