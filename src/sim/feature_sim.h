// Feature-level simulator for back-end tests: landmarks on the world's surfaces observed by a rig
// along a ground-truth trajectory (visibility with occlusion), pixel noise, outliers and the IMU.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "camera/rig.h"
#include "imu/imu_types.h"
#include "sim/imu_simulator.h"
#include "sim/trajectory.h"
#include "sim/world.h"

namespace geoflow {

enum class SimWorldKind { kRoom, kCorridorLoop };

// How landmarks are observed (shared by the full scenario and observe_landmarks).
struct ObservationOptions {
  double pixel_noise_sigma = 1.0;  // pixels at octave 0; octave o uses sigma * octave_scale^o
  int num_octaves = 1;             // octaves 0..num_octaves-1, drawn with weight 1/scale^(2o)
  double octave_scale = 1.2;
  double outlier_fraction = 0.0;   // exactly round(fraction * observations) become outliers
  double image_border = 2.0;       // pixels; projections closer to the edge are not observed
  double min_range = 0.2;          // metres from the camera centre
  double max_range = 30.0;
};

struct FeatureScenarioOptions {
  SimWorldKind world = SimWorldKind::kRoom;
  Rig rig;                          // must have at least one camera
  MotionStyle motion = MotionStyle::kHandheld;
  double seconds = 10.0;
  double keyframe_rate_hz = 10.0;   // keyframes at start + k / rate
  int num_landmarks = 2000;
  ObservationOptions observation;
  ImuNoise imu_noise;
  ImuSimOptions imu;                // its seed is replaced by one derived from `seed`
  uint64_t seed = 0;                // world, trajectory, landmarks, noise and IMU all follow it
};

struct FeatureObservation {
  int keyframe = 0;
  int camera = 0;
  int landmark = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();       // measured: noisy, or random if outlier
  Eigen::Vector2d uv_true = Eigen::Vector2d::Zero();  // noise-free projection
  int octave = 0;
  bool is_outlier = false;
};

struct FeatureScenario {
  World world;
  std::shared_ptr<const SimTrajectory> trajectory;
  Rig rig;
  std::vector<BodyState> keyframes;           // ground truth
  std::vector<Eigen::Vector3d> landmarks_w;
  std::vector<int> landmark_quads;            // quad each landmark lies on
  std::vector<FeatureObservation> observations;  // ordered by keyframe, camera, landmark
  SimulatedImu imu;
  ImuNoise noise;
  std::vector<Eigen::Vector3d> keyframe_b_g, keyframe_b_a;  // true biases at each keyframe
};

// Builds the world and trajectory named by the options, then simulate_features on them.
// Throws geoflow::Error on bad options (empty rig, non-positive rates, fractions outside [0,1]).
FeatureScenario make_feature_scenario(const FeatureScenarioOptions& options);

// Same on a given world and trajectory (options.world and options.motion are ignored).
FeatureScenario simulate_features(const World& world,
                                  std::shared_ptr<const SimTrajectory> trajectory,
                                  const FeatureScenarioOptions& options);

// True when camera `camera` of the body pose T_w_b sees the landmark: it projects into the image
// (with the border), its range is within [min_range, max_range], it faces the camera, and the ray
// from the camera centre reaches the landmark's quad first (landmark_quad < 0: no quad known,
// nothing may lie in front of it). uv_true gets the projection.
bool landmark_visible(const World& world, const Rig& rig, std::size_t camera, const SE3& T_w_b,
                      const Eigen::Vector3d& landmark_w, int landmark_quad,
                      const ObservationOptions& options, Eigen::Vector2d* uv_true);

// All observations of the landmarks from the keyframes, with noise, octaves and outliers drawn
// from the seed.
std::vector<FeatureObservation> observe_landmarks(const World& world, const Rig& rig,
                                                  const std::vector<BodyState>& keyframes,
                                                  const std::vector<Eigen::Vector3d>& landmarks_w,
                                                  const std::vector<int>& landmark_quads,
                                                  const ObservationOptions& options,
                                                  uint64_t seed);

}  // namespace geoflow
