// Ray-casting renderer of a textured World through the real camera models of a Rig: 8-bit
// gray images with illumination, vignetting and sensor noise, and optional metric depth.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "camera/rig.h"
#include "geometry/se3.h"
#include "sim/texture.h"
#include "sim/world.h"

namespace geoflow {

// Per camera and frame: the camera response out = 255 * gain * (radiance / 255)^gamma + offset,
// radiance = texture gray level times vignetting. `black` renders an all-zero image (a dead or
// covered camera).
struct CameraLighting {
  double gain = 1.0;
  double offset = 0.0;
  double gamma = 1.0;
  bool black = false;
};

// What a depth image holds: z along the optical axis (RGB-D sensors, TUM) or range along the ray.
enum class DepthKind { kZ, kRange };

struct RenderOptions {
  // Footprint-aware anisotropic filtering (up to 4 trilinear taps); false = isotropic trilinear.
  bool anisotropic = true;
  // Gaussian sensor noise in gray levels (0 = none); deterministic for the noise seed.
  double sensor_noise_sigma = 1.0;
  // Relative darkening at the edge of the image circle (fisheye) or image corner (pinhole):
  // vignetting = 1 - strength * (r / r_max)^2.
  double fisheye_vignetting = 0.3;
  double pinhole_vignetting = 0.0;
  // Worker threads for one image (0 = all hardware threads, 1 = the calling thread only).
  int threads = 0;
  double max_distance_m = 1000.0;
  // Cast every ray with World::intersect (on the tile's candidate quads) instead of the
  // renderer's equivalent test with per-frame precomputed terms; slower, for reference.
  bool exact_world_intersect = false;
};

// Body poses per band of image rows, for rolling-shutter rendering: band b covers rows
// [b * rows_per_band, (b + 1) * rows_per_band); rows beyond the last band use the last pose.
struct RowBandPoses {
  int rows_per_band = 1;
  std::vector<SE3> T_w_b;
};

// One rendered view. `depth_m` (CV_32F, metres, 0 = no hit) and `incidence_cos` (CV_32F,
// |cos| of the angle between the ray and the surface normal, 0 = no hit) are filled only when
// depth was asked for.
struct RenderedView {
  cv::Mat image;  // CV_8UC1
  cv::Mat depth_m;
  cv::Mat incidence_cos;
};

// Renders every camera of a rig. The constructor precomputes, per camera, each pixel's bearing,
// angular footprint and vignetting (pixels the model cannot unproject, e.g. outside the fisheye
// image circle, stay black), so a frame costs one ray intersection and one texture sample per
// pixel. Per frame, each 16x16-pixel tile first culls the quads its cone of rays cannot reach
// (wrong side of the plane, outside the bounding sphere); the rays then run World::intersect's
// ray-rectangle test on the few that remain, with the terms that depend only on the camera
// position computed once per tile (same nearest hit, several times faster; see
// RenderOptions::exact_world_intersect). The world and textures must outlive the renderer, unchanged.
class RigRenderer {
 public:
  RigRenderer(const World& world, const SceneTextures& textures, const Rig& rig,
              const RenderOptions& options = RenderOptions());
  ~RigRenderer();
  RigRenderer(const RigRenderer&) = delete;
  RigRenderer& operator=(const RigRenderer&) = delete;

  // Camera k of the body pose T_w_b. `noise_seed` drives the sensor noise (use a different one
  // per camera and frame). Depth is computed when want_depth; kZ needs a camera whose rays all
  // point forward (bearing z > 0); rays with z <= 0 get depth 0.
  RenderedView render(std::size_t camera, const SE3& T_w_b, const CameraLighting& lighting,
                      uint64_t noise_seed, bool want_depth = false, DepthKind depth_kind = DepthKind::kZ) const;
  // The same with one body pose per band of rows (a rolling shutter; see sim/exposure.h), and
  // the sensor noise sigma scaled by noise_scale (e.g. sqrt(n) for one of n sub-exposures that
  // are averaged). Each band's rays are cast from its own pose (the tile culling is redone per
  // band), so the result is exact for piecewise-constant poses.
  RenderedView render(std::size_t camera, const RowBandPoses& poses, const CameraLighting& lighting,
                      uint64_t noise_seed, bool want_depth = false, DepthKind depth_kind = DepthKind::kZ,
                      double noise_scale = 1.0) const;

  // Which pixels of camera k unproject (CV_8UC1, 255 = valid).
  cv::Mat valid_mask(std::size_t camera) const;
  std::size_t num_cameras() const { return rig_.size(); }
  const Rig& rig() const { return rig_; }

 private:
  struct PixelRay {
    Eigen::Vector3f bearing_c;  // unit, camera frame
    float angle = 0.0f;          // angular size of the pixel (radians)
    float vignetting = 1.0f;
    bool valid = false;
  };
  // The cone (unit axis and half angle, camera frame) holding every ray of one pixel tile.
  struct TileCone {
    Eigen::Vector3d axis_c = Eigen::Vector3d::UnitZ();
    double half_angle = 0.0;
    bool any_valid = false;
  };
  struct Parallel;
  static constexpr int kTile = 16;

  const World& world_;
  const SceneTextures& textures_;
  Rig rig_;
  RenderOptions options_;
  std::vector<std::vector<PixelRay>> rays_;  // per camera, row-major
  std::vector<std::vector<TileCone>> tiles_;  // per camera, row-major tiles
  std::vector<Eigen::Vector3d> quad_centres_;  // bounding spheres of the world's quads
  std::vector<double> quad_radii_;
  std::vector<Eigen::Vector3d> quad_normals_;
  std::unique_ptr<Parallel> parallel_;
};

// Metric depth (CV_32F metres) to a 16-bit PNG image: round(depth * scale), 0 where the depth
// is invalid or does not fit in 16 bits.
cv::Mat depth_to_uint16(const cv::Mat& depth_m, double scale = 5000.0);

}  // namespace geoflow
