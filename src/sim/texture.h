// Procedural, seeded surface textures for the simulator: one mip-mapped 8-bit image per quad,
// sampled with footprint-aware (trilinear, optionally anisotropic) filtering by the renderer.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace geoflow {

class World;

struct TextureOptions {
  // Texel density of mip level 0. 400/m matches a 460 px focal length at ~1.1 m.
  double texels_per_metre = 400.0;
  // Cap on all level-0 texels of a world; the density is lowered uniformly to respect it
  // (8-bit texels plus mip levels: about 1.34 bytes each, so 6e8 stays under ~0.8 GB).
  std::size_t max_total_texels = 600000000;
  // Optional folder of images (png/jpg/...); when set, every textured quad shows one of them,
  // chosen by its texture seed, tiled at `image_tile_metres` per image width.
  std::string image_folder;
  double image_tile_metres = 2.0;
};

// Draws the level-0 image of one procedural texture, `width` x `height` texels at `texels_per_metre`.
// Normal textures: multi-octave value noise plus random rectangles, rotated boxes, circles,
// ellipses (blobs) and lines with sizes log-uniform from ~1 cm to ~60 cm and random gray levels,
// so there are corners at every scale. Low-texture ones: nearly flat gray with faint smooth noise.
// Deterministic for (width, height, texels_per_metre, seed, low_texture).
cv::Mat make_procedural_texture_image(int width, int height, double texels_per_metre,
                                      uint64_t seed, bool low_texture);

// One quad's texture: level 0 at `texels_per_metre()` plus a Gaussian (pyrDown) mip pyramid.
// Surface coordinates (s, t) are metres from the quad origin along axis_u / axis_v; texel (i, j)
// of level 0 covers s in [i, i+1] / density. Outside the image the edge texel repeats.
class Texture {
 public:
  Texture() = default;
  Texture(const cv::Mat& level0, double texels_per_metre);

  // Isotropic trilinear sample; `footprint_m` is the width of the pixel's footprint on the
  // surface in metres. Returns a gray level in [0, 255].
  float sample(const Eigen::Vector2d& st, double footprint_m) const;
  // Anisotropic sample: the footprint is an ellipse with axes `minor_m` and `major_m` (metres),
  // the major one along the unit `major_dir_st`. Takes up to 4 trilinear taps along it.
  float sample_anisotropic(const Eigen::Vector2d& st, const Eigen::Vector2d& major_dir_st,
                           double minor_m, double major_m) const;

  int levels() const { return static_cast<int>(levels_.size()); }
  const cv::Mat& level(int i) const { return levels_.at(static_cast<std::size_t>(i)); }
  double texels_per_metre() const { return texels_per_metre_; }

 private:
  float bilinear(int level, double x, double y) const;
  float trilinear(double x0, double y0, double lod) const;

  std::vector<cv::Mat> levels_;  // CV_8UC1, level k is 2^k times coarser
  std::vector<double> level_scale_;  // 2^-k
  double texels_per_metre_ = 1.0;
};

// The textures of every quad of a world, built once (in parallel over quads).
class SceneTextures {
 public:
  SceneTextures(const World& world, const TextureOptions& options = TextureOptions());

  const Texture& texture(int quad_index) const { return textures_.at(static_cast<std::size_t>(quad_index)); }
  std::size_t size() const { return textures_.size(); }
  // Level-0 density actually used (lower than asked when the texel cap applied).
  double texels_per_metre() const { return texels_per_metre_; }
  std::size_t total_texels() const;

 private:
  std::vector<Texture> textures_;
  double texels_per_metre_ = 0.0;
};

// Loads every readable image of a folder as 8-bit gray, sorted by file name.
// Throws InputError when the folder is missing or holds no image.
std::vector<cv::Mat> load_texture_images(const std::string& folder);

}  // namespace geoflow
