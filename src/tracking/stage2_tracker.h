// Stage 2 of the tracker (2D -> 2D): the per-camera geometric check of frame-to-frame tracks
// that have no map point, on bearings, with the rotation between the two frames when known.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "camera/camera_model.h"
#include "tracking/bearing_ransac.h"
#include "tracking/tracking_options.h"

namespace geoflow {

struct Stage2Result {
  std::vector<bool> inlier;    // per track; a track whose pixel does not back-project is out
  bool checked = false;        // false: too few tracks for a model, all kept (inlier = true)
  bool used_rotation = false;  // the known-rotation (2-point) check ran, not the 8-point one
  int num_outliers = 0;
};

// Tracks i go from uv_prev[i] (previous frame) to uv_cur[i] (this frame) in one camera.
// R_prev_cur: the camera's rotation from this frame to the previous one (p_prev = R p_cur + t),
// e.g. from the IMU or the motion-only BA; without it the 8-point model is used.
// `seed` makes the RANSAC draws reproducible (mix in the frame index and the camera).
Stage2Result check_tracks_2d(const CameraModel& model, const std::vector<Eigen::Vector2f>& uv_prev,
                             const std::vector<Eigen::Vector2f>& uv_cur,
                             const std::optional<Eigen::Matrix3d>& R_prev_cur,
                             const TrackingOptions& options, uint64_t seed);

// A well-mixed seed for (base seed, frame index, camera): splitmix64 of the three.
uint64_t mix_seed(uint64_t seed, uint64_t frame_index, uint64_t camera);

}  // namespace geoflow
