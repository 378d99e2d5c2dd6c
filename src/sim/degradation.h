// Scheduled degradations of a simulated sequence: a camera blacked out or occluded for an
// interval, illumination ramps and sudden changes per camera, and low-texture surfaces.
#pragma once

#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <vector>

#include "sim/render.h"
#include "sim/world.h"

namespace geoflow {

enum class OutageKind {
  kBlack,     // the camera delivers all-zero images (dead camera, lens cap)
  kOccluded,  // a dark, blurred object close to the lens hides a large part of the view
};

// Camera `camera` is degraded for t in [start_ns, end_ns).
struct CameraOutage {
  int camera = 0;
  int64_t start_ns = 0;
  int64_t end_ns = 0;
  OutageKind kind = OutageKind::kBlack;
};

// A change of the camera response (CameraLighting) of one camera (or all, camera = -1):
// the factors ramp linearly from 1 at start_ns to their values at ramp_end_ns (ramp_end_ns ==
// start_ns: a sudden change) and hold until until_ns, after which they are gone again.
// gain and gamma multiply, offset adds.
struct IlluminationChange {
  int camera = -1;
  int64_t start_ns = 0;
  int64_t ramp_end_ns = 0;
  int64_t until_ns = std::numeric_limits<int64_t>::max();
  double gain = 1.0;
  double offset = 0.0;
  double gamma = 1.0;
};

// Everything that changes the images of a sequence over time besides the motion.
struct DegradationSchedule {
  // Session-wide camera response (e.g. a second session in another light).
  CameraLighting base_lighting;
  // Slow auto-exposure-like gain wobble per camera: gain *= 1 + drift_amplitude * sin(...),
  // period drift_period_s, with a per-camera phase from `seed`.
  double drift_amplitude = 0.03;
  double drift_period_s = 9.0;
  uint64_t seed = 0;
  std::vector<CameraOutage> outages;
  std::vector<IlluminationChange> illumination_changes;

  // The camera response of camera k at time t (black during a kBlack outage).
  CameraLighting lighting(int camera, int64_t t_ns) const;
  // The outage active for camera k at t, or nullptr.
  const CameraOutage* outage(int camera, int64_t t_ns) const;
  // Applies a kOccluded outage active at t to camera k's rendered image (no-op otherwise).
  void apply_occlusion(int camera, int64_t t_ns, cv::Mat* image) const;
};

// Auto-exposure gain steps of all cameras: from start_ns + period_s on, every period_s until
// end_ns, the gain jumps to a new level and holds it until the next jump (a camera whose
// auto-exposure settles in discrete steps). Each jump changes the brightness by a factor of
// 1 + s or 1 / (1 + s), s uniform in [0.5, 1] * max_step, upwards when the level is below 1 and
// downwards when above (so the levels stay within a step of 1). Appends to illumination_changes.
void add_auto_exposure_steps(DegradationSchedule* schedule, int64_t start_ns, int64_t end_ns, double period_s,
                             double max_step, uint64_t seed);

// Darkens the image under a seeded, soft-edged blob (an object near the lens) covering roughly
// `coverage` of the image, entering from a random side.
void occlude_image(cv::Mat* image, double coverage, uint64_t seed);

// Marks all walls (QuadKind::kWall) low-texture; returns how many quads changed.
int make_walls_low_texture(World* world);

}  // namespace geoflow
