// How a real camera turns motion into an image: rolling-shutter readout (each row exposed at its
// own time) and motion blur (each row integrates the motion over its exposure time).
#pragma once

#include <cstddef>
#include <cstdint>

#include "sim/render.h"
#include "sim/trajectory.h"

namespace geoflow {

// Timing of one camera's exposure. Convention: the frame stamp is the centre of the middle row's
// exposure, so row v is exposed over [c_v - exposure_s / 2, c_v + exposure_s / 2] with
// c_v = stamp + (v - (rows - 1) / 2) * line_delay_s. Row 0 is read first. Centring keeps the
// image's mean time at its stamp: what is simulated is the skew and the smear, not a stamp lag.
struct ExposureTiming {
  // Readout time from one row to the next (0 = global shutter). A Kinect v1 / webcam-like
  // rolling shutter reads 480 rows in ~30 ms: 62.5 us per row at 480 rows.
  double line_delay_s = 0.0;
  // Shutter open time of each row (0 = instantaneous).
  double exposure_s = 0.0;
  // Sub-exposures averaged over exposure_s (1 = no blur). Each one is rendered with the sensor
  // noise scaled by sqrt(blur_samples), so the average carries the configured noise.
  int blur_samples = 1;
  // Rows cast from one pose: the rolling shutter is piecewise constant over this many rows.
  int rows_per_band = 4;

  // True when the image differs from an instantaneous global-shutter render.
  bool active() const { return line_delay_s > 0.0 || (exposure_s > 0.0 && blur_samples > 1); }
  // Time (s) of the centre of row v's exposure relative to the frame stamp.
  double row_offset_s(double row, int rows) const { return (row - 0.5 * (rows - 1)) * line_delay_s; }
};

// Throws geoflow::Error for negative times, blur_samples < 1 or rows_per_band < 1.
void check_exposure_timing(const ExposureTiming& timing);

// Camera `camera` of the renderer, body on `trajectory`, frame stamp t_ns: the average of
// blur_samples renders evenly spread over the exposure, each casting every band of rows from the
// body pose at that band's time (band centre row). Image only (CV_8UC1); an inactive timing
// gives exactly renderer.render(camera, trajectory.at(t_ns).T_w_b, ...).
cv::Mat render_exposed(const RigRenderer& renderer, std::size_t camera, const SimTrajectory& trajectory, int64_t t_ns,
                       const CameraLighting& lighting, uint64_t noise_seed, const ExposureTiming& timing);

}  // namespace geoflow
