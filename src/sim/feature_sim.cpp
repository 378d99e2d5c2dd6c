#include "sim/feature_sim.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>

#include "common/error.h"
#include "sim/sim_random.h"

namespace geoflow {
namespace {

void check_observation_options(const ObservationOptions& o) {
  auto fail = [](const std::string& what) { throw Error("feature simulator: " + what); };
  if (!(o.pixel_noise_sigma >= 0.0) || !std::isfinite(o.pixel_noise_sigma)) {
    fail("pixel_noise_sigma must be finite and >= 0");
  }
  if (o.num_octaves < 1 || o.num_octaves > 16) fail("num_octaves must be in [1, 16]");
  if (!(o.octave_scale >= 1.0) || !std::isfinite(o.octave_scale)) fail("octave_scale must be >= 1");
  if (!(o.outlier_fraction >= 0.0 && o.outlier_fraction <= 1.0)) {
    fail("outlier_fraction must be in [0, 1], got " + std::to_string(o.outlier_fraction));
  }
  if (!(o.image_border >= 0.0) || !std::isfinite(o.image_border)) fail("image_border must be >= 0");
  if (!(o.min_range >= 0.0) || !(o.max_range > o.min_range) || !std::isfinite(o.max_range)) {
    fail("need 0 <= min_range < max_range (finite)");
  }
}

// Octave o drawn with weight scale^(-2o), as an image pyramid spreads features by level area.
int draw_octave(std::mt19937_64& rng, const ObservationOptions& o) {
  if (o.num_octaves == 1) return 0;
  double total = 0.0;
  for (int i = 0; i < o.num_octaves; ++i) total += std::pow(o.octave_scale, -2.0 * i);
  double pick = uniform01(rng) * total;
  for (int i = 0; i < o.num_octaves; ++i) {
    pick -= std::pow(o.octave_scale, -2.0 * i);
    if (pick < 0.0) return i;
  }
  return o.num_octaves - 1;
}

}  // namespace

bool landmark_visible(const World& world, const Rig& rig, std::size_t camera, const SE3& T_w_b,
                      const Eigen::Vector3d& landmark_w, int landmark_quad,
                      const ObservationOptions& options, Eigen::Vector2d* uv_true) {
  Eigen::Vector2d uv;
  if (!rig.project(camera, T_w_b, landmark_w, &uv)) return false;
  if (!rig.model(camera).in_image(uv, options.image_border)) return false;
  const Eigen::Vector3d centre_w = T_w_b * rig.T_b_c(camera).translation();
  const Eigen::Vector3d ray = landmark_w - centre_w;
  const double range = ray.norm();
  if (range < options.min_range || range > options.max_range) return false;
  const double tolerance = 1e-7 * std::max(1.0, range);
  RayHit hit;
  if (landmark_quad >= 0) {
    if (landmark_quad >= static_cast<int>(world.quads.size())) {
      throw Error("landmark_visible: landmark quad " + std::to_string(landmark_quad) +
                  " out of range");
    }
    // Seen from the free side of its surface, and that surface is the first thing on the ray.
    if (world.quads[landmark_quad].normal().dot(-ray) <= 0.0) return false;
    if (!world.intersect(centre_w, ray, &hit, range + tolerance)) return false;
    if (hit.quad_index != landmark_quad) return false;
  } else if (world.intersect(centre_w, ray, &hit, range - tolerance)) {
    return false;  // something lies in front of a free-floating landmark
  }
  if (uv_true != nullptr) *uv_true = uv;
  return true;
}

std::vector<FeatureObservation> observe_landmarks(const World& world, const Rig& rig,
                                                  const std::vector<BodyState>& keyframes,
                                                  const std::vector<Eigen::Vector3d>& landmarks_w,
                                                  const std::vector<int>& landmark_quads,
                                                  const ObservationOptions& options,
                                                  uint64_t seed) {
  check_observation_options(options);
  if (!landmark_quads.empty() && landmark_quads.size() != landmarks_w.size()) {
    throw Error("observe_landmarks: landmark_quads must be empty or match landmarks_w in size");
  }
  std::vector<FeatureObservation> out;
  for (std::size_t f = 0; f < keyframes.size(); ++f) {
    for (std::size_t k = 0; k < rig.size(); ++k) {
      for (std::size_t l = 0; l < landmarks_w.size(); ++l) {
        const int quad = landmark_quads.empty() ? -1 : landmark_quads[l];
        Eigen::Vector2d uv;
        if (!landmark_visible(world, rig, k, keyframes[f].T_w_b, landmarks_w[l], quad, options,
                              &uv)) {
          continue;
        }
        FeatureObservation obs;
        obs.keyframe = static_cast<int>(f);
        obs.camera = static_cast<int>(k);
        obs.landmark = static_cast<int>(l);
        obs.uv_true = uv;
        obs.uv = uv;
        out.push_back(obs);
      }
    }
  }
  // Noise and octaves in observation order (deterministic), then an exact outlier count.
  std::mt19937_64 noise_rng(derive_seed(seed, 0x401u));
  for (FeatureObservation& obs : out) {
    obs.octave = draw_octave(noise_rng, options);
    const double sigma = options.pixel_noise_sigma * std::pow(options.octave_scale, obs.octave);
    const double du = gaussian(noise_rng), dv = gaussian(noise_rng);
    obs.uv = obs.uv_true + sigma * Eigen::Vector2d(du, dv);
  }
  const std::size_t outliers =
      static_cast<std::size_t>(std::llround(options.outlier_fraction * out.size()));
  if (outliers > 0) {
    std::mt19937_64 outlier_rng(derive_seed(seed, 0x071u));
    std::vector<std::size_t> order(out.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    // Partial Fisher-Yates: the first `outliers` entries are a uniform random subset.
    for (std::size_t i = 0; i < outliers; ++i) {
      const std::size_t j = i + uniform_index(outlier_rng, order.size() - i);
      std::swap(order[i], order[j]);
    }
    for (std::size_t i = 0; i < outliers; ++i) {
      FeatureObservation& obs = out[order[i]];
      const CameraModel& model = rig.model(obs.camera);
      const double b = options.image_border;
      // A random pixel at least 20 px (or as far as the image allows) from the true one.
      for (int attempt = 0; attempt < 100; ++attempt) {
        obs.uv = Eigen::Vector2d(uniform(outlier_rng, b - 0.5, model.width() - 0.5 - b),
                                 uniform(outlier_rng, b - 0.5, model.height() - 0.5 - b));
        if ((obs.uv - obs.uv_true).norm() > 20.0) break;
      }
      obs.is_outlier = true;
    }
  }
  return out;
}

FeatureScenario simulate_features(const World& world,
                                  std::shared_ptr<const SimTrajectory> trajectory,
                                  const FeatureScenarioOptions& options) {
  if (trajectory == nullptr) throw Error("simulate_features: null trajectory");
  if (options.rig.size() == 0) throw Error("simulate_features: the rig has no cameras");
  if (!(options.keyframe_rate_hz > 0.0) || !std::isfinite(options.keyframe_rate_hz)) {
    throw Error("simulate_features: keyframe_rate_hz must be > 0");
  }
  if (options.num_landmarks < 0) throw Error("simulate_features: num_landmarks must be >= 0");
  check_observation_options(options.observation);

  FeatureScenario s;
  s.world = world;
  s.trajectory = std::move(trajectory);
  s.rig = options.rig;
  s.noise = options.imu_noise;
  ImuSimOptions imu_options = options.imu;
  imu_options.seed = derive_seed(options.seed, 0x1A1u);
  s.imu = simulate_imu(*s.trajectory, s.noise, imu_options);

  const int64_t start = s.trajectory->start_ns(), end = s.trajectory->end_ns();
  const double period_ns = 1e9 / options.keyframe_rate_hz;
  for (int64_t k = 0;; ++k) {
    const int64_t t = start + static_cast<int64_t>(std::llround(k * period_ns));
    if (t > end) break;
    s.keyframes.push_back(s.trajectory->at(t));
    // True bias: the latest IMU sample at or before the keyframe (the simulator holds it).
    std::size_t i = 0;
    const auto it = std::upper_bound(
        s.imu.samples.begin(), s.imu.samples.end(), t,
        [](int64_t time, const ImuSample& sample) { return time < sample.t_ns; });
    if (it != s.imu.samples.begin()) i = static_cast<std::size_t>(it - s.imu.samples.begin()) - 1;
    s.keyframe_b_g.push_back(s.imu.b_g.empty() ? Eigen::Vector3d::Zero() : s.imu.b_g[i]);
    s.keyframe_b_a.push_back(s.imu.b_a.empty() ? Eigen::Vector3d::Zero() : s.imu.b_a[i]);
  }

  for (const SurfacePoint& p :
       sample_surface(s.world, options.num_landmarks, derive_seed(options.seed, 0x1A4Du))) {
    s.landmarks_w.push_back(p.point_w);
    s.landmark_quads.push_back(p.quad_index);
  }
  s.observations = observe_landmarks(s.world, s.rig, s.keyframes, s.landmarks_w,
                                     s.landmark_quads, options.observation,
                                     derive_seed(options.seed, 0x0B5u));
  return s;
}

FeatureScenario make_feature_scenario(const FeatureScenarioOptions& options) {
  const bool room = options.world == SimWorldKind::kRoom;
  World world = room ? make_room_world(options.seed) : make_corridor_loop_world(options.seed);
  std::shared_ptr<const SimTrajectory> trajectory =
      room ? make_room_trajectory(options.motion, options.seconds, options.seed)
           : make_corridor_loop_trajectory(options.motion, options.seconds, options.seed);
  return simulate_features(world, std::move(trajectory), options);
}

}  // namespace geoflow
