#include "sim/render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "common/error.h"
#include "sim/sim_random.h"

namespace geoflow {

struct RigRenderer::Parallel {
  explicit Parallel(int threads) : arena(threads > 0 ? threads : tbb::task_arena::automatic), serial(threads == 1) {}
  tbb::task_arena arena;
  bool serial;

  template <typename Body>
  void for_rows(int rows, const Body& body) {
    if (serial) {
      body(0, rows);
      return;
    }
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8),
                        [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
    });
  }
};

namespace {

// Angle between two unit vectors, accurate for small angles.
double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Approximately standard-normal value from a hash of (seed, index): the sum of four 16-bit
// uniforms (Irwin-Hall), rescaled. Hand-written because it is deterministic per pixel whatever
// the thread split, and much cheaper than a seeded std::normal_distribution per row.
float hashed_gaussian(uint64_t seed, uint64_t index) {
  const uint64_t h = derive_seed(seed, index);
  const double sum = static_cast<double>(h & 0xFFFF) + static_cast<double>((h >> 16) & 0xFFFF) +
                     static_cast<double>((h >> 32) & 0xFFFF) + static_cast<double>(h >> 48);
  constexpr double kScale = 1.0 / 65535.0;
  return static_cast<float>((sum * kScale - 2.0) * 1.7320508075688772);
}

// One quad a pixel tile's rays may hit, with the terms of the ray-plane intersection that are
// fixed for one camera position.
struct Candidate {
  Eigen::Vector3d normal, axis_u, axis_v;
  double plane = 0.0;     // normal . (quad origin - camera origin)
  double origin_u = 0.0;  // (camera origin - quad origin) . axis_u
  double origin_v = 0.0;
  double size_u = 0.0, size_v = 0.0;
  int quad = -1;
};

}  // namespace

RigRenderer::RigRenderer(const World& world, const SceneTextures& textures, const Rig& rig,
                         const RenderOptions& options)
    : world_(world), textures_(textures), rig_(rig), options_(options), parallel_(new Parallel(options.threads)) {
  if (textures.size() != world.quads.size()) {
    throw Error("RigRenderer: the textures were built for a different world (" + std::to_string(textures.size()) +
                " textures, " + std::to_string(world.quads.size()) + " quads)");
  }
  rays_.resize(rig_.size());
  for (std::size_t k = 0; k < rig_.size(); ++k) {
    const CameraModel& model = rig_.model(k);
    const int w = model.width(), h = model.height();
    std::vector<PixelRay>& rays = rays_[k];
    rays.assign(static_cast<std::size_t>(w) * h, PixelRay());
    const std::vector<double> intr = model.intrinsics();
    const Eigen::Vector2d principal(intr.at(2), intr.at(3));
    const bool fisheye = model.type_name() == "kannala-brandt";
    const double strength = fisheye ? options_.fisheye_vignetting : options_.pinhole_vignetting;
    parallel_->for_rows(h, [&](int r0, int r1) {
      for (int v = r0; v < r1; ++v) {
        for (int u = 0; u < w; ++u) {
          Eigen::Vector3d b;
          if (!model.unproject(Eigen::Vector2d(u, v), &b)) continue;
          // Pixel footprint: mean angle to the horizontal and vertical neighbours (whichever side
          // unprojects), so rays at the image-circle edge still get a size.
          double angle_sum = 0.0;
          int angle_count = 0;
          for (const auto& step : {Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)}) {
            Eigen::Vector3d nb;
            if (model.unproject(Eigen::Vector2d(u, v) + step, &nb) ||
                model.unproject(Eigen::Vector2d(u, v) - step, &nb)) {
              angle_sum += angle_between(b, nb.normalized());
              ++angle_count;
            }
          }
          PixelRay& ray = rays[static_cast<std::size_t>(v) * w + u];
          ray.bearing_c = b.normalized().cast<float>();
          ray.angle = static_cast<float>(angle_count > 0 ? angle_sum / angle_count : 1e-3);
          ray.valid = true;
        }
      }
    });
    // Vignetting by distance from the principal point, relative to the farthest valid pixel.
    double r_max = 0.0;
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        if (rays[static_cast<std::size_t>(v) * w + u].valid) r_max = std::max(r_max, (Eigen::Vector2d(u, v) - principal).norm());
      }
    }
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        PixelRay& ray = rays[static_cast<std::size_t>(v) * w + u];
        if (!ray.valid || r_max <= 0.0) continue;
        const double rel = (Eigen::Vector2d(u, v) - principal).norm() / r_max;
        ray.vignetting = static_cast<float>(std::max(0.0, 1.0 - strength * rel * rel));
      }
    }
    // Ray cones of the pixel tiles, from the very bearings the renderer uses.
    const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
    std::vector<TileCone>& tiles = tiles_.emplace_back(static_cast<std::size_t>(tiles_x) * tiles_y);
    for (int ty = 0; ty < tiles_y; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        TileCone& cone = tiles[static_cast<std::size_t>(ty) * tiles_x + tx];
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        const int u1 = std::min(w, (tx + 1) * kTile), v1 = std::min(h, (ty + 1) * kTile);
        for (int v = ty * kTile; v < v1; ++v) {
          for (int u = tx * kTile; u < u1; ++u) {
            const PixelRay& ray = rays[static_cast<std::size_t>(v) * w + u];
            if (ray.valid) sum += ray.bearing_c.cast<double>();
            cone.any_valid = cone.any_valid || ray.valid;
          }
        }
        if (!cone.any_valid) continue;
        // A tile of a > 180 deg fisheye can hold opposite rays; then every quad is a candidate.
        cone.axis_c = sum.norm() > 1e-9 ? Eigen::Vector3d(sum.normalized()) : Eigen::Vector3d::UnitZ();
        for (int v = ty * kTile; v < v1; ++v) {
          for (int u = tx * kTile; u < u1; ++u) {
            const PixelRay& ray = rays[static_cast<std::size_t>(v) * w + u];
            if (ray.valid) cone.half_angle = std::max(cone.half_angle, angle_between(cone.axis_c, ray.bearing_c.cast<double>()));
          }
        }
        cone.half_angle += 1e-6;
      }
    }
  }
  for (const TexturedQuad& q : world_.quads) {
    quad_centres_.push_back(q.origin + 0.5 * q.size_u * q.axis_u + 0.5 * q.size_v * q.axis_v);
    quad_radii_.push_back(0.5 * std::hypot(q.size_u, q.size_v) + 1e-9);
    quad_normals_.push_back(q.normal());
  }
}

RigRenderer::~RigRenderer() = default;

cv::Mat RigRenderer::valid_mask(std::size_t camera) const {
  const CameraModel& model = rig_.model(camera);
  cv::Mat mask(model.height(), model.width(), CV_8UC1);
  const auto& rays = rays_.at(camera);
  for (int v = 0; v < mask.rows; ++v) {
    for (int u = 0; u < mask.cols; ++u) mask.at<uint8_t>(v, u) = rays[static_cast<std::size_t>(v) * mask.cols + u].valid ? 255 : 0;
  }
  return mask;
}

RenderedView RigRenderer::render(std::size_t camera, const SE3& T_w_b, const CameraLighting& lighting,
                                 uint64_t noise_seed, bool want_depth, DepthKind depth_kind) const {
  RowBandPoses poses;
  poses.rows_per_band = std::max(1, rig_.model(camera).height());
  poses.T_w_b = {T_w_b};
  return render(camera, poses, lighting, noise_seed, want_depth, depth_kind, 1.0);
}

RenderedView RigRenderer::render(std::size_t camera, const RowBandPoses& poses, const CameraLighting& lighting,
                                 uint64_t noise_seed, bool want_depth, DepthKind depth_kind,
                                 double noise_scale) const {
  if (poses.T_w_b.empty() || poses.rows_per_band < 1) {
    throw Error("RigRenderer: row-band poses need at least one pose and rows_per_band >= 1");
  }
  if (!(noise_scale >= 0.0) || !std::isfinite(noise_scale)) throw Error("RigRenderer: noise_scale must be >= 0");
  const CameraModel& model = rig_.model(camera);
  const int w = model.width(), h = model.height();
  RenderedView view;
  view.image = cv::Mat::zeros(h, w, CV_8UC1);
  if (want_depth) {
    view.depth_m = cv::Mat::zeros(h, w, CV_32F);
    view.incidence_cos = cv::Mat::zeros(h, w, CV_32F);
  }
  if (lighting.black) return view;
  if (!(lighting.gain >= 0.0) || !(lighting.gamma > 0.0) || !std::isfinite(lighting.offset)) {
    throw Error("RigRenderer: camera lighting needs gain >= 0, gamma > 0 and a finite offset");
  }

  // Camera response as a table over radiance in quarter gray levels (pow per pixel is slow).
  constexpr int kLutSize = 1024;
  std::array<float, kLutSize + 1> response;
  for (int i = 0; i <= kLutSize; ++i) {
    const double radiance = i * (256.0 / kLutSize);
    response[static_cast<std::size_t>(i)] =
        static_cast<float>(255.0 * lighting.gain * std::pow(std::min(radiance, 255.0) / 255.0, lighting.gamma) + lighting.offset);
  }

  const SE3& T_b_c = rig_.T_b_c(camera);
  const auto& rays = rays_.at(camera);
  const float noise_sigma = static_cast<float>(options_.sensor_noise_sigma * noise_scale);

  // Texture sample with the pixel's footprint, camera response, noise, depth of one ray hit.
  // dir_st is the ray direction's component in the surface (axis_u, axis_v) coordinates.
  auto shade = [&](int quad_index, double distance, const Eigen::Vector2d& st, double cos_incidence,
                   const Eigen::Vector2d& dir_st, const PixelRay& ray, std::size_t idx, uint8_t* out, float* depth,
                   float* incidence) {
    const double minor = distance * ray.angle;
    const double major = minor / std::max(cos_incidence, 0.02);
    const Texture& texture = textures_.texture(quad_index);
    float radiance;
    if (options_.anisotropic && major > 1.5 * minor) {
      // The footprint stretches along the ray's projection onto the surface.
      const double n = dir_st.norm();
      radiance = n > 1e-9 ? texture.sample_anisotropic(st, dir_st / n, minor, major) : texture.sample(st, major);
    } else {
      radiance = texture.sample(st, options_.anisotropic ? minor : major);
    }
    radiance *= ray.vignetting;
    const float pos = std::clamp(radiance, 0.0f, 255.999f) * (kLutSize / 256.0f);
    const int i0 = static_cast<int>(pos);
    float value = response[static_cast<std::size_t>(i0)] +
                  (pos - i0) * (response[static_cast<std::size_t>(i0) + 1] - response[static_cast<std::size_t>(i0)]);
    if (noise_sigma > 0.0f) value += noise_sigma * hashed_gaussian(noise_seed, idx);
    *out = static_cast<uint8_t>(std::clamp(value + 0.5f, 0.0f, 255.0f));  // round half up
    if (depth != nullptr) {
      const double d = depth_kind == DepthKind::kZ ? distance * ray.bearing_c.z() : distance;
      *depth = d > 0.0 ? static_cast<float>(d) : 0.0f;
      *incidence = static_cast<float>(cos_incidence);
    }
  };

  const auto& tiles = tiles_.at(camera);
  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
  const std::size_t num_quads = world_.quads.size();
  const double max_distance = options_.max_distance_m;

  const std::size_t bands = poses.T_w_b.size();
  parallel_->for_rows(tiles_y, [&](int ty0, int ty1) {
    std::vector<Candidate> candidates;  // the quads one tile's rays can reach
    World candidate_world;              // the same, for the World::intersect reference path
    for (int ty = ty0; ty < ty1; ++ty) {
      const int tile_v1 = std::min(h, (ty + 1) * kTile);
      // The tile row's rows split where the pose bands change; each segment is cast from its pose.
      for (int seg_v0 = ty * kTile; seg_v0 < tile_v1;) {
        const std::size_t band = std::min(bands - 1, static_cast<std::size_t>(seg_v0 / poses.rows_per_band));
        const int seg_v1 =
            band + 1 >= bands ? tile_v1 : std::min(tile_v1, static_cast<int>(band + 1) * poses.rows_per_band);
        const SE3 T_w_c = poses.T_w_b[band] * T_b_c;
        const Eigen::Matrix3d R_w_c = T_w_c.rotation();
        const Eigen::Vector3d origin = T_w_c.translation();
        for (int tx = 0; tx < tiles_x; ++tx) {
          const TileCone& cone = tiles[static_cast<std::size_t>(ty) * tiles_x + tx];
          if (!cone.any_valid) continue;
          const Eigen::Vector3d axis_w = R_w_c * cone.axis_c;
          candidates.clear();
          candidate_world.quads.clear();
          for (std::size_t q = 0; q < num_quads; ++q) {
            const TexturedQuad& quad = world_.quads[q];
            // Both tests are conservative, so the nearest hit is unchanged.
            // (1) Some ray of the cone must point towards the quad's plane: with beta the angle
            // between the axis and the normal pointing at the camera, the rays make angles in
            // [beta - alpha, beta + alpha] with it, and one must exceed 90 deg.
            const double side = quad_normals_[q].dot(origin - quad.origin);
            const double cos_beta = (side >= 0.0 ? 1.0 : -1.0) * quad_normals_[q].dot(axis_w);
            const double beta = std::acos(std::clamp(cos_beta, -1.0, 1.0));
            if (beta + cone.half_angle < 0.5 * M_PI - 1e-9) continue;
            // (2) The cone must reach the quad's bounding sphere.
            const Eigen::Vector3d d = quad_centres_[q] - origin;
            const double dist = d.norm();
            const double r = quad_radii_[q];
            if (dist > r) {
              const double angle = std::acos(std::clamp(axis_w.dot(d) / dist, -1.0, 1.0));
              if (angle > cone.half_angle + std::asin(r / dist)) continue;
            }
            Candidate c;
            c.normal = quad_normals_[q];
            c.axis_u = quad.axis_u;
            c.axis_v = quad.axis_v;
            c.plane = c.normal.dot(quad.origin - origin);
            c.origin_u = (origin - quad.origin).dot(quad.axis_u);
            c.origin_v = (origin - quad.origin).dot(quad.axis_v);
            c.size_u = quad.size_u;
            c.size_v = quad.size_v;
            c.quad = static_cast<int>(q);
            candidates.push_back(c);
            if (options_.exact_world_intersect) candidate_world.quads.push_back(quad);
          }
          if (candidates.empty()) continue;
          const int u1 = std::min(w, (tx + 1) * kTile);
          for (int v = seg_v0; v < seg_v1; ++v) {
            uint8_t* out = view.image.ptr<uint8_t>(v);
            float* depth_row = want_depth ? view.depth_m.ptr<float>(v) : nullptr;
            float* cos_row = want_depth ? view.incidence_cos.ptr<float>(v) : nullptr;
            for (int u = tx * kTile; u < u1; ++u) {
              const std::size_t idx = static_cast<std::size_t>(v) * w + u;
              const PixelRay& ray = rays[idx];
              if (!ray.valid) continue;
              const Eigen::Vector3d dir = (R_w_c * ray.bearing_c.cast<double>()).normalized();
              float* depth_px = want_depth ? &depth_row[u] : nullptr;
              float* cos_px = want_depth ? &cos_row[u] : nullptr;
              if (options_.exact_world_intersect) {
                RayHit hit;
                if (!candidate_world.intersect(origin, dir, &hit, max_distance)) continue;
                const Candidate& c = candidates[static_cast<std::size_t>(hit.quad_index)];
                shade(c.quad, hit.distance, hit.surface_st, std::abs(dir.dot(c.normal)),
                      Eigen::Vector2d(dir.dot(c.axis_u), dir.dot(c.axis_v)), ray, idx, &out[u], depth_px, cos_px);
                continue;
              }
              // World::intersect's ray-rectangle test on the candidates, with the per-frame terms
              // precomputed: distance = n.(q0 - o) / n.d, s = (o - q0).u + distance d.u, same for t.
              double best = max_distance, best_s = 0.0, best_t = 0.0, best_denom = 0.0, best_du = 0.0, best_dv = 0.0;
              const Candidate* best_c = nullptr;
              for (const Candidate& c : candidates) {
                const double denom = c.normal.dot(dir);
                if (std::abs(denom) < 1e-14) continue;
                const double distance = c.plane / denom;
                if (!(distance > 1e-9) || distance >= best) continue;
                const double du = c.axis_u.dot(dir);
                const double s_hit = c.origin_u + distance * du;
                if (s_hit < 0.0 || s_hit > c.size_u) continue;
                const double dv = c.axis_v.dot(dir);
                const double t_hit = c.origin_v + distance * dv;
                if (t_hit < 0.0 || t_hit > c.size_v) continue;
                best = distance;
                best_s = s_hit;
                best_t = t_hit;
                best_denom = denom;
                best_du = du;
                best_dv = dv;
                best_c = &c;
              }
              if (best_c == nullptr) continue;
              shade(best_c->quad, best, Eigen::Vector2d(best_s, best_t), std::abs(best_denom),
                    Eigen::Vector2d(best_du, best_dv), ray, idx, &out[u], depth_px, cos_px);
            }
          }
        }
        seg_v0 = seg_v1;
      }
    }
  });
  return view;
}

cv::Mat depth_to_uint16(const cv::Mat& depth_m, double scale) {
  if (depth_m.type() != CV_32F) throw Error("depth_to_uint16: depth must be CV_32F metres");
  if (!(scale > 0.0)) throw Error("depth_to_uint16: scale must be positive");
  cv::Mat out(depth_m.size(), CV_16UC1);
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* in = depth_m.ptr<float>(v);
    uint16_t* o = out.ptr<uint16_t>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      const double q = std::round(static_cast<double>(in[u]) * scale);
      o[u] = (std::isfinite(q) && q > 0.0 && q <= 65535.0) ? static_cast<uint16_t>(q) : 0;
    }
  }
  return out;
}

}  // namespace geoflow
