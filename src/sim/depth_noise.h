// An RGB-D-like (structured-light / Kinect) noise model for rendered depth images:
// depth-dependent Gaussian noise, disparity quantisation, and holes at grazing angles, at depth
// discontinuities and on dark surfaces.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

namespace geoflow {

struct DepthNoiseOptions {
  // Axial sigma(z) = sigma_base + sigma_quadratic * (z - sigma_z0)^2 metres (Nguyen et al. 2012).
  double sigma_base = 0.0012;
  double sigma_quadratic = 0.0019;
  double sigma_z0 = 0.4;
  // Disparity quantisation: d = focal_baseline / z pixels, rounded to 1 / subpixel_steps.
  // 0 disables it. 580 px * 7.5 cm and 1/8 px are Kinect v1 figures.
  double focal_baseline_px_m = 580.0 * 0.075;
  double subpixel_steps = 8.0;
  // Valid range of the sensor; depth outside becomes 0.
  double min_depth_m = 0.3;
  double max_depth_m = 10.0;
  // Holes: where |cos(incidence)| < grazing_cos always, and with edge_hole_probability where a
  // 4-neighbour's depth differs by more than edge_relative_jump * z (depth discontinuities).
  double grazing_cos = 0.12;
  double edge_relative_jump = 0.05;
  double edge_hole_probability = 0.6;
  // Holes on dark surfaces, where the projected pattern is too weak to be matched: with
  // dark_hole_probability where the albedo image (see apply_depth_noise) is below
  // dark_albedo_level gray levels. 0 disables them.
  double dark_albedo_level = 0.0;
  double dark_hole_probability = 1.0;
};

// Kinect v1 (structured light): sigma(z) = 1.425e-3 * z^2 m, the pure quadratic law of
// Khoshelham & Elberink 2012 (sigma_z = z^2 * sigma_d / (f b) for disparity noise sigma_d; with
// f b = 43.5 px m this is sigma_d ~ 0.06 px), 1/8 px disparity steps, 0.5-4.5 m range, holes at
// grazing angles, at depth discontinuities (probability 0.8) and on dark surfaces (< 40 gray).
DepthNoiseOptions kinect_v1_depth_noise();

// Returns a noisy copy of `depth_m` (CV_32F metres, 0 = invalid). `incidence_cos` (CV_32F,
// |cos| between ray and surface normal) may be empty, which disables grazing-angle holes;
// `albedo` (CV_8UC1, the surface's gray level without exposure changes) may be empty, which
// disables dark-surface holes. Deterministic for a seed.
cv::Mat apply_depth_noise(const cv::Mat& depth_m, const cv::Mat& incidence_cos, const DepthNoiseOptions& options,
                          uint64_t seed, const cv::Mat& albedo = cv::Mat());

// sigma(z) of the model, metres.
double depth_noise_sigma(const DepthNoiseOptions& options, double z_m);

}  // namespace geoflow
