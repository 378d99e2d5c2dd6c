// The system's own YAML configuration as typed option structs with defaults and range checks;
// unknown keys are errors (typos), and describe() says what was loaded and what is a default.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "imu/imu_types.h"
#include "io/dataset_options.h"

namespace geoflow {

// How the pipeline runs.
struct RunConfig {
  std::string mode = "deterministic";  // deterministic (all stages in turn, reproducible) | realtime (threads)
  int64_t seed = 0;                    // seed of every random draw (RANSAC, ...)
  int threads = 0;                     // worker threads for per-camera work; 0 = hardware concurrency
  // Realtime: the tracker waits before it hands local mapping a keyframe while this many are
  // queued or being mapped. 0 = never: with wait_for_local_ba (below) none ever is; without it,
  // waiting (1, 2) bought no accuracy on room-rig3-fisheye (docs/run.md).
  int mapping_backlog = 0;
  // Realtime: after handing local mapping a keyframe the tracker waits until local mapping is
  // done with it (triangulation, IMU initialisation, local BA, culling), so the frames after a
  // keyframe are tracked on the map deterministic mode would give them. Without the wait the tracker runs a
  // keyframe ahead on a map that is still being adjusted: room-rig3-fisheye, 20 s, no loops,
  // ATE 2.6-4.4 cm (the IMU refinement's scale off by 1-3 %) against 0.55 cm with it and 0.29 cm
  // deterministic (docs/results.md).
  bool wait_for_local_ba = true;
};

struct DatasetConfig {
  std::string format = "euroc";        // euroc | tum | kitti
  double sync_tolerance_ms = 2.0;      // camera timestamps within this form one multi-frame
  double depth_tolerance_ms = 20.0;    // depth <-> image association (TUM associate.py: 20 ms)
  double start_s = 0.0;                // skip frames before first frame + start_s
  double end_s = -1.0;                 // stop after first frame + end_s; < 0 = to the end
  bool grayscale = true;               // convert colour images to gray
  int image_bits = 0;                  // bits in use of 16-bit intensity images (9..16); 0 = detected
  std::string tum_intrinsics;          // TUM without camchain.yaml: fr1|fr2|fr3|ros ("" = from the folder name)
  int camera_count = 0;                // use cameras 0..camera_count-1 only (e.g. 1: EuRoC mono); 0 = all
};

struct ImuConfig {
  bool use_imu = true;                 // false: visual-only even when the dataset has an IMU
  // Overrides of the dataset's noise densities (Kalibr names and units); unset = the dataset's.
  std::optional<double> gyroscope_noise_density;
  std::optional<double> gyroscope_random_walk;
  std::optional<double> accelerometer_noise_density;
  std::optional<double> accelerometer_random_walk;
  double gravity_magnitude = kGravityMagnitude;  // m/s^2

  // `dataset_noise` with the overrides applied.
  ImuNoise apply_overrides(const ImuNoise& dataset_noise) const;
};

struct FeaturesConfig {
  std::string frontend = "orb";        // orb (ORB + bag of words) | nn (SuperPoint + LightGlue + MixVPR)
  int max_keypoints_per_camera = 500;
  int pyramid_levels = 8;
  double scale_factor = 1.2;           // pyramid scale between levels
  int fast_threshold = 20;             // ORB's FAST threshold ...
  int min_fast_threshold = 7;          // ... and the fallback in cells where nothing was found
  int grid_cell_px = 30;               // keypoints are spread over cells of this size
  std::string nn_model_dir;            // TorchScript models for frontend nn
  double nn_keypoint_threshold = 0.005;  // SuperPoint detection score threshold
};

struct TrackingConfig {
  int klt_window = 21;                 // pyramidal Lucas-Kanade window (odd), pixels
  int klt_levels = 3;                  // pyramid levels above the image
  int klt_max_iterations = 30;
  double klt_forward_backward_px = 1.0;  // a flow track must come back within this
  bool anchor_alignment = true;        // refine map-point tracks against their anchor image
  double epipolar_threshold_deg = 0.5;  // cross-view check: bearing angle to the epipolar plane
  double reprojection_threshold_px = 3.0;  // inlier threshold of motion-only BA and PnP
  double search_radius_px = 15.0;      // stage 1 window around the predicted projection
  int descriptor_max_distance = 50;    // ORB Hamming distance accepted as a match
  double descriptor_ratio = 0.8;       // best / second-best distance ratio
  int min_tracked_per_camera = 15;     // below this a camera is considered lost
  int min_tracked_total = 30;          // below this (all cameras) tracking is lost
  int max_tracks_per_camera = 180;     // flow tracks kept per camera (new ones detected below 70 %)
  // Detection and re-attachment of the local map also when fewer than this share of
  // max_tracks_per_camera of a camera's tracks carry a map point (0: the track count alone).
  double reattach_below_ratio = 0.25;
};

struct MappingConfig {
  double keyframe_parallax_px = 10.0;  // mean parallax to the last keyframe that makes a new one
  double keyframe_max_interval_s = 0.5;  // ... or at least this often
  double keyframe_min_tracked_ratio = 0.5;  // ... or when tracked points fall below this share
  int local_window_size = 10;          // keyframes optimized by local VI-BA
  int local_ba_iterations = 10;
  double min_triangulation_angle_deg = 1.0;
  double redundant_keyframe_ratio = 0.9;  // cull a keyframe when this share of its points is seen by 3 others
  bool fuse_neighbours = false;        // fuse duplicate points of each new keyframe and its neighbours (docs/run.md)
};

struct LoopConfig {
  bool enabled = true;
  int min_inliers = 30;                // generalized-PnP inliers to accept a loop
  int candidates = 3;                  // database hits verified per query
  int min_keyframe_gap = 30;           // candidates must be at least this many keyframes old
  int ransac_iterations = 300;
  double ransac_threshold_px = 3.0;
  bool global_ba = true;               // global BA after the pose graph
  int global_ba_iterations = 20;       // solver iterations of that global BA (per round)
  int global_ba_max_keyframes = 200;   // larger maps: a BA of the loop's welded area instead (0: always global)
  // Vocabulary file (DBoW2 text, e.g. ORBvoc.txt, or geoflow's binary; docs/vocabulary.md),
  // relative to the working directory. Empty: loop closure is off (with a warning if enabled).
  std::string vocabulary;
  std::string retrieval = "unified";   // unified (A({v_k}) of all cameras) | reference_camera (camera 0)
  int consistency_queries = 3;         // consecutive keyframes that must find the same place
  double min_time_gap_s = 0.0;         // candidates at least this much older than the query
  int keyframes_after_loop = 10;       // keyframes not queried after a corrected loop
  // Retrain the vocabulary on the map's own keyframes at 16, 32, 64, ... keyframes and swap it
  // in (docs/vocabulary.md, "A vocabulary adapted to the run"). Off: it lost on recall there.
  bool adapt_vocabulary = false;
};

struct DepthConfig {
  bool use_depth = true;               // use depth images when the dataset has them
  double depth_scale = 5000.0;         // 16-bit PNG units per metre
  double min_depth_m = 0.1;            // depth outside [min, max] is treated as missing
  double max_depth_m = 10.0;
  double gicp_max_correspondence_m = 0.2;
  int gicp_max_iterations = 20;
};

struct OutputConfig {
  std::string trajectory_frame = "body";  // body (IMU) | camera
  int trajectory_camera = 0;           // which camera when trajectory_frame is camera
  bool keyframes_only = false;         // write keyframe poses only
};

struct SystemConfig {
  RunConfig run;
  DatasetConfig dataset;
  ImuConfig imu;
  FeaturesConfig features;
  TrackingConfig tracking;
  MappingConfig mapping;
  LoopConfig loop;
  DepthConfig depth;
  OutputConfig output;

  std::string source = "defaults";       // the file it was loaded from
  std::vector<std::string> keys_from_file;  // "section.key" given in that file

  // Every option, one per line, grouped by section; values set by the file are marked with '*'.
  std::string describe() const;
  // The dataset reader options these settings mean.
  DatasetReaderOptions reader_options() const;
};

SystemConfig default_system_config();

// Unknown sections or keys, wrong types and values out of range throw InputError naming the
// file, the key and the line. Sections and keys may be omitted (defaults apply).
SystemConfig load_system_config(const std::string& path);
// Same for YAML text in memory; `name` stands for the file in messages.
SystemConfig parse_system_config(const std::string& text, const std::string& name);

// Range and consistency checks for a config built in code; throws Error naming the key.
void validate_system_config(const SystemConfig& config);

// YAML text with every option and a comment for each; load_system_config reads it back equal.
std::string system_config_to_yaml(const SystemConfig& config);

}  // namespace geoflow
