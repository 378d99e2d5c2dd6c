#include "sim/exposure.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/error.h"
#include "sim/sim_random.h"

namespace geoflow {

void check_exposure_timing(const ExposureTiming& timing) {
  if (!(timing.line_delay_s >= 0.0) || !(timing.exposure_s >= 0.0) || !std::isfinite(timing.line_delay_s) ||
      !std::isfinite(timing.exposure_s)) {
    throw Error("exposure timing: line delay and exposure time must be finite and >= 0");
  }
  if (timing.blur_samples < 1 || timing.rows_per_band < 1) {
    throw Error("exposure timing: blur_samples and rows_per_band must be >= 1");
  }
}

cv::Mat render_exposed(const RigRenderer& renderer, std::size_t camera, const SimTrajectory& trajectory, int64_t t_ns,
                       const CameraLighting& lighting, uint64_t noise_seed, const ExposureTiming& timing) {
  check_exposure_timing(timing);
  if (!timing.active()) return renderer.render(camera, trajectory.at(t_ns).T_w_b, lighting, noise_seed).image;
  const int rows = renderer.rig().model(camera).height();
  const int band_rows = timing.line_delay_s > 0.0 ? timing.rows_per_band : std::max(1, rows);
  const int bands = (rows + band_rows - 1) / band_rows;
  const int samples = timing.exposure_s > 0.0 ? timing.blur_samples : 1;
  const double noise_scale = std::sqrt(static_cast<double>(samples));
  cv::Mat sum;
  for (int j = 0; j < samples; ++j) {
    // Sub-exposure centres at (j + 1/2) / n of the exposure, relative to its centre.
    const double sub_s = samples == 1 ? 0.0 : ((j + 0.5) / samples - 0.5) * timing.exposure_s;
    RowBandPoses poses;
    poses.rows_per_band = band_rows;
    poses.T_w_b.reserve(static_cast<std::size_t>(bands));
    for (int b = 0; b < bands; ++b) {
      const int first = b * band_rows, last = std::min(rows, first + band_rows) - 1;
      const double offset_s = timing.row_offset_s(0.5 * (first + last), rows) + sub_s;
      poses.T_w_b.push_back(trajectory.at(t_ns + static_cast<int64_t>(std::llround(offset_s * 1e9))).T_w_b);
    }
    const cv::Mat image =
        renderer.render(camera, poses, lighting, derive_seed(noise_seed, static_cast<uint64_t>(j)), false,
                        DepthKind::kZ, noise_scale)
            .image;
    if (samples == 1) return image;
    if (sum.empty()) sum = cv::Mat::zeros(image.size(), CV_32F);
    cv::accumulate(image, sum);
  }
  cv::Mat out;
  sum.convertTo(out, CV_8UC1, 1.0 / samples);  // rounds to nearest, saturates
  return out;
}

}  // namespace geoflow
