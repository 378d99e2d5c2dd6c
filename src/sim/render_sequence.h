// Renders a whole simulated sequence (SequenceSpec) to disk: textures, every camera image and
// depth image, IMU, ground truth and calibration, plus an optional contact-sheet preview.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "io/trajectory.h"
#include "sim/imu_simulator.h"
#include "sim/render.h"
#include "sim/sequence_presets.h"

namespace geoflow {

struct SequenceProgress {
  std::size_t frame = 0;   // frames done so far
  std::size_t frames = 0;  // total
  double render_ms = 0.0;  // wall ms of this frame's rendering, all cameras
  double mean_render_ms_per_image = 0.0;  // so far, per camera image (wall)
  double mean_render_cpu_ms_per_image = 0.0;  // so far, per camera image, CPU time of all threads
};

struct RenderSequenceOptions {
  // Worker threads for rendering and writing (0 = all hardware threads).
  int threads = 0;
  // Contact sheet of `preview_frames` evenly spaced frames of every camera (and depth stream).
  std::string preview_path;
  int preview_frames = 4;
  std::function<void(const SequenceProgress&)> progress;
};

struct SequenceReport {
  std::string out_dir;
  std::size_t frames = 0;
  std::size_t cameras = 0;
  int64_t first_ns = 0;
  int64_t last_ns = 0;
  std::size_t imu_samples = 0;
  double texture_seconds = 0.0;            // building the textures (wall)
  std::size_t texels = 0;                  // all mip levels
  double render_ms_per_image = 0.0;        // wall ms per camera image (mean)
  // CPU ms (all threads) per camera image: the single-core cost, whatever the machine's load.
  double render_cpu_ms_per_image = 0.0;
  double write_ms_per_frame = 0.0;         // wall ms to encode and write one multi-frame
  double total_seconds = 0.0;
};

// Writes `spec` to out_dir (EuRoC layout, plus TUM when spec.write_tum_layout) and
// out_dir/simulation.txt, a `key: value` record of the parameters with `complete: true` once
// everything is written. An existing out_dir must be empty or hold an earlier simulation
// (recognised by its simulation.txt), whose files are replaced; anything else throws Error.
SequenceReport render_sequence(const SequenceSpec& spec, const std::string& out_dir,
                               const RenderSequenceOptions& options = RenderSequenceOptions());

// The depth image of camera k for the frame stamped t on the real-sensor path: rendered at
// t + spec.depth_time_offset_ns from one pose (global shutter), all holes (zeros) for a dropped
// frame (probability spec.depth_drop_probability, drawn from noise_seed), and with
// spec.add_depth_noise the noise model, whose dark-surface holes follow the albedo (the gray
// render with a neutral response and no sensor noise).
cv::Mat render_sensor_depth(const SequenceSpec& spec, const RigRenderer& renderer, std::size_t k, int64_t t,
                            DepthKind kind, uint64_t noise_seed);

// Ground-truth states at the IMU sample times: trajectory pose and velocity with the true biases.
std::vector<GroundTruthState> ground_truth_states(const SimTrajectory& trajectory, const SimulatedImu& imu);

}  // namespace geoflow
