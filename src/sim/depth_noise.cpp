#include "sim/depth_noise.h"

#include <cmath>

#include "common/error.h"
#include "sim/sim_random.h"

namespace geoflow {

double depth_noise_sigma(const DepthNoiseOptions& options, double z_m) {
  const double dz = z_m - options.sigma_z0;
  return options.sigma_base + options.sigma_quadratic * dz * dz;
}

DepthNoiseOptions kinect_v1_depth_noise() {
  DepthNoiseOptions o;
  o.sigma_base = 0.0;
  o.sigma_quadratic = 1.425e-3;
  o.sigma_z0 = 0.0;
  o.focal_baseline_px_m = 580.0 * 0.075;
  o.subpixel_steps = 8.0;
  o.min_depth_m = 0.5;
  o.max_depth_m = 4.5;
  o.edge_hole_probability = 0.8;
  o.dark_albedo_level = 40.0;
  o.dark_hole_probability = 0.9;
  return o;
}

cv::Mat apply_depth_noise(const cv::Mat& depth_m, const cv::Mat& incidence_cos, const DepthNoiseOptions& options,
                          uint64_t seed, const cv::Mat& albedo) {
  if (depth_m.type() != CV_32F) throw Error("apply_depth_noise: depth must be CV_32F metres");
  const bool have_cos = !incidence_cos.empty();
  if (have_cos && (incidence_cos.type() != CV_32F || incidence_cos.size() != depth_m.size())) {
    throw Error("apply_depth_noise: incidence_cos must be CV_32F and the size of the depth image");
  }
  const bool have_albedo = !albedo.empty() && options.dark_albedo_level > 0.0;
  if (!albedo.empty() && (albedo.type() != CV_8UC1 || albedo.size() != depth_m.size())) {
    throw Error("apply_depth_noise: albedo must be CV_8UC1 and the size of the depth image");
  }
  std::mt19937_64 rng(seed);
  cv::Mat out = cv::Mat::zeros(depth_m.size(), CV_32F);
  const int w = depth_m.cols, h = depth_m.rows;
  for (int v = 0; v < h; ++v) {
    const float* in = depth_m.ptr<float>(v);
    float* o = out.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const double z = in[u];
      // Draw the random numbers for every pixel so the noise of one pixel does not depend on
      // whether its neighbours were valid.
      const double n = gaussian(rng);
      const double edge_draw = uniform01(rng);
      // Drawn only with an albedo image, so runs without one keep their random sequence.
      const double dark_draw = have_albedo ? uniform01(rng) : 1.0;
      if (!(z > 0.0)) continue;
      if (have_cos && incidence_cos.at<float>(v, u) < options.grazing_cos) continue;
      if (have_albedo && albedo.at<uint8_t>(v, u) < options.dark_albedo_level &&
          dark_draw < options.dark_hole_probability) {
        continue;
      }
      bool edge = false;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4 && !edge; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
        const double zn = depth_m.at<float>(vv, uu);
        edge = zn <= 0.0 || std::abs(zn - z) > options.edge_relative_jump * z;
      }
      if (edge && edge_draw < options.edge_hole_probability) continue;
      double noisy = z + depth_noise_sigma(options, z) * n;
      if (options.focal_baseline_px_m > 0.0 && options.subpixel_steps > 0.0 && noisy > 0.0) {
        const double disparity = options.focal_baseline_px_m / noisy;
        const double quantised = std::round(disparity * options.subpixel_steps) / options.subpixel_steps;
        noisy = quantised > 0.0 ? options.focal_baseline_px_m / quantised : 0.0;
      }
      if (noisy < options.min_depth_m || noisy > options.max_depth_m) continue;
      o[u] = static_cast<float>(noisy);
    }
  }
  return out;
}

}  // namespace geoflow
