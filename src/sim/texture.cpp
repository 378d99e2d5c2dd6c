#include "sim/texture.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/error.h"
#include "sim/sim_random.h"
#include "sim/world.h"

namespace geoflow {
namespace {

// A grid of uniform values in [-1, 1].
cv::Mat random_grid(int rows, int cols, std::mt19937_64& rng) {
  cv::Mat grid(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    float* row = grid.ptr<float>(r);
    for (int c = 0; c < cols; ++c) row[c] = static_cast<float>(uniform(rng, -1.0, 1.0));
  }
  return grid;
}

// Multi-octave value noise: random grids with cells from `largest_cell_m` down to 2-4 texels,
// octave k weighted amplitude * decay^k, added to *acc. Built like a Laplacian pyramid: the sum
// of the coarse octaves is upsampled 2x (bicubic, by OpenCV) and the next grid added, so only
// the last upsampling runs at the full texture size.
void add_fractal_noise(cv::Mat* acc, double texels_per_metre, double largest_cell_m,
                       double amplitude, double decay, std::mt19937_64& rng) {
  const double largest_cell = largest_cell_m * texels_per_metre;
  if (largest_cell < 2.0) return;
  const int octaves = 1 + static_cast<int>(std::floor(std::log2(largest_cell / 2.0)));
  const double finest_cell = std::ldexp(largest_cell, -(octaves - 1));  // in [2, 4)
  // Grid sizes from the finest up; each coarser grid covers its finer one after 2x upsampling
  // and a crop of one cell (the margin keeps the bicubic border effects outside).
  std::vector<cv::Size> sizes(static_cast<std::size_t>(octaves));
  sizes.back() = cv::Size(static_cast<int>(std::ceil(acc->cols / finest_cell)) + 4,
                          static_cast<int>(std::ceil(acc->rows / finest_cell)) + 4);
  for (int k = octaves - 2; k >= 0; --k) {
    const cv::Size& finer = sizes[static_cast<std::size_t>(k) + 1];
    sizes[static_cast<std::size_t>(k)] = cv::Size((finer.width + 1) / 2 + 2, (finer.height + 1) / 2 + 2);
  }
  cv::Mat sum = random_grid(sizes[0].height, sizes[0].width, rng) * amplitude;
  for (int k = 1; k < octaves; ++k) {
    amplitude *= decay;
    const cv::Size& size = sizes[static_cast<std::size_t>(k)];
    cv::Mat up;
    cv::resize(sum, up, cv::Size(), 2.0, 2.0, cv::INTER_CUBIC);
    sum = up(cv::Rect(1, 1, size.width, size.height)) + random_grid(size.height, size.width, rng) * amplitude;
  }
  cv::Mat full;
  cv::resize(sum, full, cv::Size(static_cast<int>(std::lround(sum.cols * finest_cell)),
                                 static_cast<int>(std::lround(sum.rows * finest_cell))), 0, 0, cv::INTER_CUBIC);
  // A random phase of the finest grid, away from the border rows.
  const int shift = static_cast<int>(finest_cell);
  const cv::Rect roi(shift + static_cast<int>(uniform_index(rng, static_cast<uint64_t>(shift))),
                     shift + static_cast<int>(uniform_index(rng, static_cast<uint64_t>(shift))), acc->cols, acc->rows);
  *acc += full(roi);
}

// Gray level of a shape: mostly full range (strong corners), some near mid gray (weak ones).
float shape_gray(std::mt19937_64& rng) {
  auto unit = [&rng] { return uniform01(rng); };
  if (unit() < 0.7) return static_cast<float>(10.0 + 235.0 * unit());
  return static_cast<float>(128.0 + 60.0 * (unit() - 0.5));
}

// A dead-leaves layer: random shapes with log-uniform sizes. Each size octave covers a fixed
// fraction of the area, which makes the statistics scale invariant (corners at all scales).
void draw_shapes(cv::Mat* acc, double texels_per_metre, std::mt19937_64& rng) {
  const double area_m2 = acc->cols * acc->rows / (texels_per_metre * texels_per_metre);
  const double min_size_m = std::max(0.012, 3.0 / texels_per_metre);
  const double max_size_m = 0.6;
  constexpr double kCoveragePerOctave = 0.14;
  std::vector<double> octave_sizes;
  for (double s = max_size_m; s >= min_size_m; s *= 0.5) octave_sizes.push_back(s);
  // Largest first so small shapes lie on top of big ones and every scale stays visible.
  for (double octave_size : octave_sizes) {
    const double mean_count = kCoveragePerOctave * area_m2 / (octave_size * octave_size);
    const long count = std::lround(mean_count * uniform(rng, 0.8, 1.2));
    for (long i = 0; i < count; ++i) {
      const double size = octave_size * std::exp2(uniform01(rng));  // within [s, 2s)
      const double size_px = size * texels_per_metre;
      const cv::Point2d centre(uniform01(rng) * acc->cols, uniform01(rng) * acc->rows);
      const double angle = uniform01(rng) * CV_PI;
      const cv::Scalar gray(shape_gray(rng));
      const double kind = uniform01(rng);
      constexpr int kShift = 4;  // sub-texel vertex precision
      constexpr double kScale = 1 << kShift;
      auto fixed = [&](double x, double y) {
        return cv::Point(static_cast<int>(std::lround(x * kScale)), static_cast<int>(std::lround(y * kScale)));
      };
      if (kind < 0.30) {  // axis-aligned rectangle
        const double w = size_px * (0.3 + 0.7 * uniform01(rng)), h = size_px * (0.3 + 0.7 * uniform01(rng));
        const cv::Point pts[4] = {fixed(centre.x - w / 2, centre.y - h / 2), fixed(centre.x + w / 2, centre.y - h / 2),
                                  fixed(centre.x + w / 2, centre.y + h / 2), fixed(centre.x - w / 2, centre.y + h / 2)};
        cv::fillConvexPoly(*acc, pts, 4, gray, cv::LINE_8, kShift);
      } else if (kind < 0.50) {  // rotated box or triangle
        const int n = uniform01(rng) < 0.5 ? 3 : 4;
        cv::Point pts[4];
        for (int k = 0; k < n; ++k) {
          const double a = angle + 2.0 * CV_PI * k / n + 0.4 * (uniform01(rng) - 0.5);
          const double r = 0.5 * size_px * (0.6 + 0.4 * uniform01(rng));
          pts[k] = fixed(centre.x + r * std::cos(a), centre.y + r * std::sin(a));
        }
        cv::fillConvexPoly(*acc, pts, n, gray, cv::LINE_8, kShift);
      } else if (kind < 0.68) {  // disc
        cv::circle(*acc, fixed(centre.x, centre.y), static_cast<int>(0.5 * size_px * kScale), gray, cv::FILLED,
                   cv::LINE_8, kShift);
      } else if (kind < 0.84) {  // blob: a random ellipse
        const cv::Size axes(static_cast<int>(0.5 * size_px * (0.3 + 0.7 * uniform01(rng)) * kScale),
                            static_cast<int>(0.5 * size_px * (0.2 + 0.5 * uniform01(rng)) * kScale));
        cv::ellipse(*acc, fixed(centre.x, centre.y), axes, angle * 180.0 / CV_PI, 0, 360, gray, cv::FILLED,
                    cv::LINE_8, kShift);
      } else {  // line segment
        const double half = 0.5 * size_px;
        const int thickness = std::max(1, static_cast<int>(std::lround(size_px * (0.04 + 0.12 * uniform01(rng)))));
        cv::line(*acc, fixed(centre.x - half * std::cos(angle), centre.y - half * std::sin(angle)),
                 fixed(centre.x + half * std::cos(angle), centre.y + half * std::sin(angle)), gray, thickness,
                 cv::LINE_8, kShift);
      }
    }
  }
}

bool has_image_extension(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".pgm" || ext == ".ppm" ||
         ext == ".tif" || ext == ".tiff";
}

// A texture made of one user image tiled at `tile_m` metres per image width, shifted by the seed.
cv::Mat tile_image_texture(const cv::Mat& image, int width, int height, double texels_per_metre, double tile_m,
                           uint64_t seed) {
  const int tile_w = std::max(4, static_cast<int>(std::lround(tile_m * texels_per_metre)));
  const int tile_h = std::max(4, static_cast<int>(std::lround(tile_w * static_cast<double>(image.rows) / image.cols)));
  cv::Mat tile;
  cv::resize(image, tile, cv::Size(tile_w, tile_h), 0, 0, tile_w < image.cols ? cv::INTER_AREA : cv::INTER_CUBIC);
  const int reps_x = width / tile_w + 2, reps_y = height / tile_h + 2;
  cv::Mat big;
  cv::repeat(tile, reps_y, reps_x, big);
  std::mt19937_64 rng(seed);
  const int off_x = static_cast<int>(uniform_index(rng, static_cast<uint64_t>(tile_w)));
  const int off_y = static_cast<int>(uniform_index(rng, static_cast<uint64_t>(tile_h)));
  return big(cv::Rect(off_x, off_y, width, height)).clone();
}

}  // namespace

cv::Mat make_procedural_texture_image(int width, int height, double texels_per_metre, uint64_t seed,
                                      bool low_texture) {
  if (width <= 0 || height <= 0 || !(texels_per_metre > 0.0)) {
    throw Error("make_procedural_texture_image: size and texel density must be positive");
  }
  std::mt19937_64 rng(seed);
  cv::Mat acc(height, width, CV_32F);
  if (low_texture) {
    // Nearly flat: a few gray levels of smooth variation and a faint grain.
    acc.setTo(cv::Scalar(115.0 + 30.0 * uniform01(rng)));
    add_fractal_noise(&acc, texels_per_metre, 1.0, 5.0, 0.5, rng);
  } else {
    acc.setTo(cv::Scalar(70.0 + 110.0 * uniform01(rng)));  // per-surface albedo
    add_fractal_noise(&acc, texels_per_metre, 1.2, 30.0, 0.75, rng);
    draw_shapes(&acc, texels_per_metre, rng);
    // Fine grain on top of the shapes so flat shape interiors still carry texture.
    add_fractal_noise(&acc, texels_per_metre, 0.08, 9.0, 0.8, rng);
  }
  cv::Mat out;
  acc.convertTo(out, CV_8U);  // saturating
  return out;
}

Texture::Texture(const cv::Mat& level0, double texels_per_metre) : texels_per_metre_(texels_per_metre) {
  if (level0.empty() || level0.type() != CV_8UC1) throw Error("Texture: level 0 must be a non-empty CV_8UC1 image");
  if (!(texels_per_metre > 0.0)) throw Error("Texture: texel density must be positive");
  levels_.push_back(level0);
  while (levels_.back().cols > 1 || levels_.back().rows > 1) {
    cv::Mat next;
    const cv::Mat& prev = levels_.back();
    cv::pyrDown(prev, next, cv::Size((prev.cols + 1) / 2, (prev.rows + 1) / 2));
    levels_.push_back(next);
  }
  for (std::size_t l = 0; l < levels_.size(); ++l) level_scale_.push_back(std::ldexp(1.0, -static_cast<int>(l)));
}

inline float Texture::bilinear(int level, double x, double y) const {
  const cv::Mat& img = levels_[static_cast<std::size_t>(level)];
  x = std::clamp(x, 0.0, static_cast<double>(img.cols - 1));
  y = std::clamp(y, 0.0, static_cast<double>(img.rows - 1));
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const uint8_t* r0 = img.ptr<uint8_t>(y0);
  const uint8_t* r1 = img.ptr<uint8_t>(y1);
  const float top = r0[x0] + fx * (r0[x1] - r0[x0]);
  const float bottom = r1[x0] + fx * (r1[x1] - r1[x0]);
  return top + fy * (bottom - top);
}

// (x0, y0) are level-0 texel coordinates (pixel-centre origin); pyrDown centres coarse texel i
// on fine texel 2i, so level k sees the same point at (x0, y0) / 2^k.
float Texture::trilinear(double x0, double y0, double lod) const {
  const int max_level = levels() - 1;
  if (lod <= 0.0) return bilinear(0, x0, y0);
  if (lod >= max_level) {
    const double scale = level_scale_[static_cast<std::size_t>(max_level)];
    return bilinear(max_level, x0 * scale, y0 * scale);
  }
  const int l = static_cast<int>(lod);
  const float f = static_cast<float>(lod - l);
  const double scale = level_scale_[static_cast<std::size_t>(l)];
  const float a = bilinear(l, x0 * scale, y0 * scale);
  const float b = bilinear(l + 1, x0 * scale * 0.5, y0 * scale * 0.5);
  return a + f * (b - a);
}

namespace {

// log2 for mip selection, to about 0.01: exponent from the bits plus a quadratic fit of the
// mantissa. Hand-written because std::log2 was a visible share of the per-pixel cost and the
// level of detail needs no more precision.
// Only for normal x > 0.
inline double fast_log2(double x) {
  uint64_t bits;
  std::memcpy(&bits, &x, sizeof(bits));
  const int exponent = static_cast<int>((bits >> 52) & 0x7FF) - 1023;
  bits = (bits & ((uint64_t{1} << 52) - 1)) | (uint64_t{1023} << 52);
  double m;
  std::memcpy(&m, &bits, sizeof(m));  // x = m * 2^exponent, m in [1, 2)
  const double t = m - 1.0;           // log2(1 + t) ~ t (1.3465 - 0.3465 t)
  return exponent + t * (1.3465 - 0.3465 * t);
}

}  // namespace

float Texture::sample(const Eigen::Vector2d& st, double footprint_m) const {
  const double footprint_texels = footprint_m * texels_per_metre_;
  const double lod = footprint_texels > 1.0 ? fast_log2(footprint_texels) : 0.0;
  return trilinear(st.x() * texels_per_metre_ - 0.5, st.y() * texels_per_metre_ - 0.5, lod);
}

float Texture::sample_anisotropic(const Eigen::Vector2d& st, const Eigen::Vector2d& major_dir_st, double minor_m,
                                  double major_m) const {
  constexpr int kMaxTaps = 4;
  const double ratio = major_m / std::max(minor_m, 1e-12);
  if (ratio < 1.5) return sample(st, std::max(minor_m, major_m));
  const int taps = std::min(kMaxTaps, static_cast<int>(std::ceil(ratio)));
  const double tap_width_m = major_m / taps;  // each tap filters one slice of the major axis
  const double footprint_texels = std::max(minor_m, tap_width_m) * texels_per_metre_;
  const double lod = footprint_texels > 1.0 ? fast_log2(footprint_texels) : 0.0;
  float sum = 0.0f;
  for (int i = 0; i < taps; ++i) {
    const double offset = ((i + 0.5) / taps - 0.5) * major_m;
    const Eigen::Vector2d p = st + offset * major_dir_st;
    sum += trilinear(p.x() * texels_per_metre_ - 0.5, p.y() * texels_per_metre_ - 0.5, lod);
  }
  return sum / static_cast<float>(taps);
}

std::vector<cv::Mat> load_texture_images(const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder, "texture folder does not exist or is not a folder");
  std::vector<fs::path> paths;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file() && has_image_extension(entry.path())) paths.push_back(entry.path());
  }
  std::sort(paths.begin(), paths.end());
  std::vector<cv::Mat> images;
  for (const auto& p : paths) {
    cv::Mat img = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    if (!img.empty() && img.cols >= 4 && img.rows >= 4) images.push_back(img);
  }
  if (images.empty()) throw InputError(folder, "texture folder holds no readable image (png, jpg, bmp, pgm, tif)");
  return images;
}

SceneTextures::SceneTextures(const World& world, const TextureOptions& options) {
  if (!(options.texels_per_metre > 0.0) || !std::isfinite(options.texels_per_metre)) {
    throw Error("SceneTextures: texels_per_metre must be positive");
  }
  double area = 0.0;
  for (const auto& q : world.quads) area += q.size_u * q.size_v;
  double density = options.texels_per_metre;
  const double wanted = area * density * density;
  if (wanted > static_cast<double>(options.max_total_texels) && area > 0.0) {
    density *= std::sqrt(static_cast<double>(options.max_total_texels) / wanted);
  }
  texels_per_metre_ = density;
  std::vector<cv::Mat> user_images;
  if (!options.image_folder.empty()) user_images = load_texture_images(options.image_folder);

  textures_.resize(world.quads.size());
  tbb::parallel_for(std::size_t{0}, world.quads.size(), [&](std::size_t i) {
    const TexturedQuad& q = world.quads[i];
    const int w = std::max(2, static_cast<int>(std::ceil(q.size_u * density)));
    const int h = std::max(2, static_cast<int>(std::ceil(q.size_v * density)));
    cv::Mat level0;
    if (!user_images.empty() && !q.low_texture) {
      const cv::Mat& img = user_images[q.texture_seed % user_images.size()];
      level0 = tile_image_texture(img, w, h, density, options.image_tile_metres, q.texture_seed);
    } else {
      level0 = make_procedural_texture_image(w, h, density, q.texture_seed, q.low_texture);
    }
    textures_[i] = Texture(level0, density);
  });
}

std::size_t SceneTextures::total_texels() const {
  std::size_t n = 0;
  for (const auto& t : textures_) {
    for (int l = 0; l < t.levels(); ++l) n += t.level(l).total();
  }
  return n;
}

}  // namespace geoflow
