#include "map/map_io_records.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/error.h"

namespace geoflow {
namespace map_io {
namespace {

constexpr std::size_t kKeypointBytes = 24;  // uv (2 f32), octave, scale, angle, response
constexpr std::size_t kStepBytes = 56;      // dt, gyro (3), accel (3): 7 f64
constexpr std::size_t kObservationBytes = 16;

void write_vec3(ByteWriter& out, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) out.f64(v(i));
}
Eigen::Vector3d read_vec3(ByteReader& in) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v(i) = in.f64();
  return v;
}

bool se3_keeps(const Eigen::Quaterniond& q) {
  return SE3(q, Eigen::Vector3d::Zero()).quaternion().coeffs() == q.coeffs();
}

// A quaternion within a few ulps of q (in its largest component) that SE3 does not change by
// normalising it: the computed squared norm rounds so that its square root is exactly 1.
Eigen::Quaterniond normalisation_fixed_point(const Eigen::Quaterniond& q) {
  if (se3_keeps(q)) return q;
  int largest = 0;
  for (int i = 1; i < 4; ++i) {
    if (std::fabs(q.coeffs()[i]) > std::fabs(q.coeffs()[largest])) largest = i;
  }
  for (int steps = 1; steps <= 32; ++steps) {
    for (double direction : {1.0, -1.0}) {
      Eigen::Quaterniond c = q;
      double& v = c.coeffs()[largest];
      for (int s = 0; s < steps; ++s) v = std::nextafter(v, direction * std::numeric_limits<double>::infinity());
      if (se3_keeps(c)) return c;
    }
  }
  return q;  // not reached for unit quaternions; the pose still loads to within one ulp
}

void write_descriptor_kind(ByteWriter& out, DescriptorKind kind) {
  out.u8(kind == DescriptorKind::kFloat ? 1 : 0);
}
DescriptorKind read_descriptor_kind(ByteReader& in) {
  const uint8_t v = in.u8();
  if (v > 1) in.fail("unknown descriptor kind " + std::to_string(v));
  return v == 1 ? DescriptorKind::kFloat : DescriptorKind::kBinary256;
}

void write_bias(ByteWriter& out, const ImuBias& b) {
  write_vec3(out, b.b_g);
  write_vec3(out, b.b_a);
}
ImuBias read_bias(ByteReader& in) {
  ImuBias b;
  b.b_g = read_vec3(in);
  b.b_a = read_vec3(in);
  return b;
}

void write_feature_set(ByteWriter& out, const FeatureSet& fs) {
  out.u32(static_cast<uint32_t>(fs.keypoints.size()));
  for (const Keypoint& kp : fs.keypoints) {
    out.f32(kp.uv.x());
    out.f32(kp.uv.y());
    out.i32(kp.octave);
    out.f32(kp.scale);
    out.f32(kp.angle);
    out.f32(kp.response);
  }
  write_mat(out, fs.descriptors, "keypoint descriptors");
  write_descriptor_kind(out, fs.kind);
  write_global_descriptor(out, fs.global);
  out.i32(fs.image_width);
  out.i32(fs.image_height);
  out.i32(fs.levels);
  out.f32(fs.scale_factor);
}

// Values the checksums cannot vouch for (a re-signed file): what matching and projection use
// must be in range, or they index out of the pyramid or overflow the pixel arithmetic.
void check_feature_values(ByteReader& in, const FeatureSet& fs) {
  constexpr int kMaxImageSide = 100000;  // as the camera models allow
  constexpr int kMaxLevels = 32;
  if (fs.keypoints.empty()) return;  // a camera that saw nothing: no size or pyramid is used
  if (fs.image_width <= 0 || fs.image_width > kMaxImageSide || fs.image_height <= 0 ||
      fs.image_height > kMaxImageSide) {
    in.fail("the image size " + std::to_string(fs.image_width) + "x" + std::to_string(fs.image_height) +
            " is not in 1.." + std::to_string(kMaxImageSide));
  }
  if (fs.levels < 1 || fs.levels > kMaxLevels) {
    in.fail("the pyramid levels " + std::to_string(fs.levels) + " are not in 1.." + std::to_string(kMaxLevels));
  }
  if (!std::isfinite(fs.scale_factor) || fs.scale_factor < 1.0f || fs.scale_factor > 4.0f) {
    in.fail("the pyramid scale factor " + std::to_string(fs.scale_factor) + " is not in [1, 4]");
  }
  // Keypoints may sit a little outside after flow, never an image away.
  const float w = static_cast<float>(fs.image_width), h = static_cast<float>(fs.image_height);
  for (std::size_t i = 0; i < fs.keypoints.size(); ++i) {
    const Keypoint& kp = fs.keypoints[i];
    const std::string name = "keypoint " + std::to_string(i);
    if (!std::isfinite(kp.uv.x()) || !std::isfinite(kp.uv.y()) || kp.uv.x() < -w || kp.uv.x() > 2.0f * w ||
        kp.uv.y() < -h || kp.uv.y() > 2.0f * h) {
      in.fail(name + " at (" + std::to_string(kp.uv.x()) + ", " + std::to_string(kp.uv.y()) +
              ") is not finite or far outside the " + std::to_string(fs.image_width) + "x" +
              std::to_string(fs.image_height) + " image");
    }
    if (kp.octave < 0 || kp.octave >= fs.levels) {
      in.fail(name + " has octave " + std::to_string(kp.octave) + ", not in 0.." + std::to_string(fs.levels - 1));
    }
    if (!std::isfinite(kp.scale) || kp.scale <= 0.0f || !std::isfinite(kp.angle) || !std::isfinite(kp.response)) {
      in.fail(name + " has a non-finite or non-positive scale, angle or response");
    }
  }
  if (!fs.descriptors.empty() && static_cast<std::size_t>(fs.descriptors.rows) != fs.keypoints.size()) {
    in.fail("has " + std::to_string(fs.descriptors.rows) + " descriptors for " + std::to_string(fs.keypoints.size()) +
            " keypoints");
  }
}

FeatureSet read_feature_set(ByteReader& in) {
  FeatureSet fs;
  const std::size_t n = in.count(kKeypointBytes, "keypoints");
  fs.keypoints.resize(n);
  for (Keypoint& kp : fs.keypoints) {
    kp.uv.x() = in.f32();
    kp.uv.y() = in.f32();
    kp.octave = in.i32();
    kp.scale = in.f32();
    kp.angle = in.f32();
    kp.response = in.f32();
  }
  fs.descriptors = read_mat(in, "keypoint descriptors");
  fs.kind = read_descriptor_kind(in);
  fs.global = read_global_descriptor(in);
  for (const auto& [node, indices] : fs.global.bow_features) {
    for (int i : indices) {
      if (i < 0 || static_cast<std::size_t>(i) >= n) {
        in.fail("bag-of-words node " + std::to_string(node) + " names keypoint " + std::to_string(i) +
                " of " + std::to_string(n));
      }
    }
  }
  fs.image_width = in.i32();
  fs.image_height = in.i32();
  fs.levels = in.i32();
  fs.scale_factor = in.f32();
  check_feature_values(in, fs);
  return fs;
}

}  // namespace

void write_se3(ByteWriter& out, const SE3& T) {
  const Eigen::Quaterniond q = normalisation_fixed_point(T.quaternion());
  for (int i = 0; i < 4; ++i) out.f64(q.coeffs()[i]);
  write_vec3(out, T.translation());
}

SE3 read_se3(ByteReader& in, const char* what) {
  Eigen::Quaterniond q;
  for (int i = 0; i < 4; ++i) q.coeffs()[i] = in.f64();
  const Eigen::Vector3d t = read_vec3(in);
  if (!q.coeffs().allFinite() || std::fabs(q.norm() - 1.0) > 1e-6 || !t.allFinite()) {
    in.fail(std::string(what) + " is not a finite pose with a unit quaternion");
  }
  return SE3(q, t);
}

void write_mat(ByteWriter& out, const cv::Mat& m, const char* what) {
  if (m.dims > 2) {
    throw Error(std::string("the ") + what + " matrix has " + std::to_string(m.dims) +
                " dimensions (2 at most)");
  }
  out.i32(m.type());
  out.i32(m.rows);
  out.i32(m.cols);
  const std::size_t row_bytes = static_cast<std::size_t>(m.cols) * m.elemSize();
  for (int r = 0; r < m.rows; ++r) out.bytes(m.ptr(r), row_bytes);
}

namespace {

// Reads a matrix, taking a single row of it from `arena` when one is given.
cv::Mat read_mat_into(ByteReader& in, const char* what, RowArena* arena) {
  const int type = in.i32();
  const int rows = in.i32();
  const int cols = in.i32();
  const int depth = CV_MAT_DEPTH(type);
  const int channels = CV_MAT_CN(type);
  if (type < 0 || depth > CV_64F || channels > 4 || CV_MAKETYPE(depth, channels) != type) {
    in.fail(std::string("the ") + what + " matrix has an unknown OpenCV type " + std::to_string(type));
  }
  if (rows < 0 || cols < 0) {
    in.fail(std::string("the ") + what + " matrix has a negative size " + std::to_string(rows) +
            "x" + std::to_string(cols));
  }
  // rows x 0 is never written (an empty matrix is 0 x cols) and would cost one pass per row:
  // 2^31 rows of nothing hung the loader (found by fuzz_map, > 5 s per input).
  if (rows > 0 && cols == 0) {
    in.fail(std::string("the ") + what + " matrix has " + std::to_string(rows) + " rows of 0 columns");
  }
  const std::size_t element = CV_ELEM_SIZE(type);
  const std::size_t row_bytes = static_cast<std::size_t>(cols) * element;
  if (rows > 0 && row_bytes > 0 && static_cast<std::size_t>(rows) > in.remaining() / row_bytes) {
    in.fail(std::string("the ") + what + " matrix (" + std::to_string(rows) + "x" +
            std::to_string(cols) + ") needs more bytes than the " + std::to_string(in.remaining()) +
            " left");
  }
  if (arena != nullptr && rows == 1 && cols > 0) {
    if (row_bytes > in.remaining()) in.fail(std::string("the ") + what + " matrix is truncated");
    cv::Mat m = arena->row(type, cols);
    in.bytes(m.ptr(0), row_bytes);
    return m;
  }
  cv::Mat m(rows, cols, type);
  for (int r = 0; r < rows; ++r) in.bytes(m.ptr(r), row_bytes);
  return m;
}

}  // namespace

cv::Mat read_mat(ByteReader& in, const char* what) { return read_mat_into(in, what, nullptr); }

cv::Mat RowArena::row(int type, int cols) {
  constexpr int kBlockRows = 4096;
  Block& block = blocks_[{type, cols}];
  if (block.rows.empty() || block.used == block.rows.rows) {
    block.rows = cv::Mat(kBlockRows, cols, type);  // a full block lives on in its rows' views
    block.used = 0;
  }
  return block.rows.row(block.used++);
}

void write_global_descriptor(ByteWriter& out, const GlobalDescriptor& g) {
  out.u32(static_cast<uint32_t>(g.bow.size()));
  for (const auto& [word, weight] : g.bow) {
    out.u32(word);
    out.f64(weight);
  }
  out.u32(static_cast<uint32_t>(g.bow_features.size()));
  for (const auto& [node, indices] : g.bow_features) {
    out.u32(node);
    out.u32(static_cast<uint32_t>(indices.size()));
    for (int i : indices) out.i32(i);
  }
  out.u32(static_cast<uint32_t>(g.dense.size()));
  for (Eigen::Index i = 0; i < g.dense.size(); ++i) out.f32(g.dense(i));
}

GlobalDescriptor read_global_descriptor(ByteReader& in) {
  GlobalDescriptor g;
  const std::size_t n_bow = in.count(12, "bag-of-words entries");
  // Written in increasing id order: each entry goes at the end of the tree (no search).
  for (std::size_t k = 0; k < n_bow; ++k) {
    const uint32_t word = in.u32();
    const double weight = in.f64();
    if (!g.bow.empty() && word <= g.bow.rbegin()->first) {
      in.fail("bag-of-words word ids do not increase (" + std::to_string(word) + ")");
    }
    g.bow.emplace_hint(g.bow.end(), word, weight);
  }
  const std::size_t n_nodes = in.count(8, "bag-of-words feature nodes");
  for (std::size_t k = 0; k < n_nodes; ++k) {
    const uint32_t node = in.u32();
    if (!g.bow_features.empty() && node <= g.bow_features.rbegin()->first) {
      in.fail("bag-of-words feature node ids do not increase (" + std::to_string(node) + ")");
    }
    const std::size_t n = in.count(4, "bag-of-words feature indices");
    std::vector<int>& indices = g.bow_features.emplace_hint(g.bow_features.end(), node, n)->second;
    for (int& i : indices) i = in.i32();
  }
  const std::size_t n_dense = in.count(4, "dense descriptor values");
  g.dense.resize(static_cast<Eigen::Index>(n_dense));
  for (std::size_t i = 0; i < n_dense; ++i) g.dense(static_cast<Eigen::Index>(i)) = in.f32();
  return g;
}

void write_preintegration(ByteWriter& out, const PreintegratedImu& imu) {
  write_bias(out, imu.linearization_bias());
  const ImuNoise& noise = imu.noise();
  out.f64(noise.gyroscope_noise_density);
  out.f64(noise.gyroscope_random_walk);
  out.f64(noise.accelerometer_noise_density);
  out.f64(noise.accelerometer_random_walk);
  out.f64(noise.rate_hz);
  const bool has_range = imu.t_start_ns().has_value() && imu.t_end_ns().has_value();
  out.u8(has_range ? 1 : 0);
  out.i64(has_range ? *imu.t_start_ns() : 0);
  out.i64(has_range ? *imu.t_end_ns() : 0);
  out.u32(static_cast<uint32_t>(imu.steps().size()));
  for (const ImuStep& step : imu.steps()) {
    out.f64(step.dt);
    write_vec3(out, step.gyro);
    write_vec3(out, step.accel);
  }
  // The integrated result, to check the re-integration on load.
  out.f64(imu.dt());
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.f64(imu.delta_R()(r, c));
  }
  write_vec3(out, imu.delta_v());
  write_vec3(out, imu.delta_p());
}

PreintegratedImu read_preintegration(ByteReader& in) {
  const ImuBias bias = read_bias(in);
  ImuNoise noise;
  noise.gyroscope_noise_density = in.f64();
  noise.gyroscope_random_walk = in.f64();
  noise.accelerometer_noise_density = in.f64();
  noise.accelerometer_random_walk = in.f64();
  noise.rate_hz = in.f64();
  const bool has_range = in.flag();
  const int64_t t_start = in.i64();
  const int64_t t_end = in.i64();
  const std::size_t n = in.count(kStepBytes, "IMU steps");
  std::vector<ImuStep> steps(n);
  for (ImuStep& step : steps) {
    step.dt = in.f64();
    step.gyro = read_vec3(in);
    step.accel = read_vec3(in);
    if (!(std::isfinite(step.dt) && step.dt > 0.0) || !step.gyro.allFinite() || !step.accel.allFinite()) {
      in.fail("an IMU step is not finite or not of positive length");
    }
  }
  const double saved_dt = in.f64();
  Eigen::Matrix3d saved_R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) saved_R(r, c) = in.f64();
  }
  const Eigen::Vector3d saved_v = read_vec3(in);
  const Eigen::Vector3d saved_p = read_vec3(in);

  if (!bias.b_g.allFinite() || !bias.b_a.allFinite()) in.fail("the IMU linearisation bias is not finite");
  for (double v : {noise.gyroscope_noise_density, noise.gyroscope_random_walk,
                   noise.accelerometer_noise_density, noise.accelerometer_random_walk}) {
    if (!std::isfinite(v) || v < 0.0) in.fail("an IMU noise density is negative or not finite");
  }
  PreintegratedImu imu(bias, noise);
  if (has_range) {
    // Steps made by add_samples last a whole number of nanoseconds; replaying each one as two
    // equal samples at its ends reproduces it exactly (the midpoint of equal values is exact)
    // and lets add_samples record the time range again.
    if (steps.empty() || t_end <= t_start) in.fail("the IMU time range is empty or reversed");
    int64_t t = t_start;
    for (const ImuStep& step : steps) {
      const double ns_real = std::round(step.dt * 1e9);
      const int64_t ns = static_cast<int64_t>(ns_real);
      // t <= t_end here, so the unsigned difference is exact.
      const uint64_t left = static_cast<uint64_t>(t_end) - static_cast<uint64_t>(t);
      if (!(ns_real >= 1.0 && ns_real < 9.0e18) || 1e-9 * static_cast<double>(ns) != step.dt ||
          left < static_cast<uint64_t>(ns)) {
        in.fail("the IMU steps do not tile the time range [" + std::to_string(t_start) + ", " +
                std::to_string(t_end) + "] ns");
      }
      const ImuSamples ends{{t, step.gyro, step.accel}, {t + ns, step.gyro, step.accel}};
      imu.add_samples(ends, t, t + ns, 0);
      t += ns;
    }
    if (t != t_end) in.fail("the IMU steps end before the time range does");
  } else {
    for (const ImuStep& step : steps) imu.integrate(step.dt, step.gyro, step.accel);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const ImuStep& got = imu.steps()[k];
    if (got.dt != steps[k].dt || got.gyro != steps[k].gyro || got.accel != steps[k].accel) {
      in.fail("IMU step " + std::to_string(k) + " does not re-integrate to its saved value");
    }
  }
  // Same code and inputs give the same bits; the tolerance only allows another compiler's
  // rounding. Anything more means the file does not describe this pre-integration.
  const double tolerance = 1e-9;
  const double err = std::max({std::fabs(imu.dt() - saved_dt), (imu.delta_R() - saved_R).cwiseAbs().maxCoeff(),
                               (imu.delta_v() - saved_v).cwiseAbs().maxCoeff(),
                               (imu.delta_p() - saved_p).cwiseAbs().maxCoeff()});
  if (!(err <= tolerance * (1.0 + saved_v.norm() + saved_p.norm() + saved_dt))) {
    in.fail("the IMU pre-integration re-integrates to deltas " + std::to_string(err) +
            " away from the saved ones");
  }
  return imu;
}

void write_keyframe(ByteWriter& out, const KeyFrame& kf,
                    const std::vector<std::vector<MapPointId>>& point_ids) {
  // A file that could not be loaded back is refused now rather than discovered later.
  if (!kf.T_w_b.quaternion().coeffs().allFinite() || !kf.T_w_b.translation().allFinite()) {
    throw Error("keyframe " + std::to_string(kf.id) + " has a non-finite pose");
  }
  out.i64(kf.id);
  out.i64(kf.t_ns);
  write_se3(out, kf.T_w_b);
  write_vec3(out, kf.v_w);
  write_bias(out, kf.bias);
  out.i64(kf.previous);
  out.i64(kf.next);
  out.u8(kf.fixed ? 1 : 0);
  out.u32(static_cast<uint32_t>(kf.cameras.size()));
  for (std::size_t c = 0; c < kf.cameras.size(); ++c) {
    const KeyFrameCamera& cam = kf.cameras[c];
    write_feature_set(out, cam.features);
    const std::size_t n = cam.features.keypoints.size();
    // The side arrays always have one entry per keypoint (the map resizes them so).
    for (std::size_t i = 0; i < n; ++i) out.i64(i < point_ids[c].size() ? point_ids[c][i] : kNoMapPoint);
    for (std::size_t i = 0; i < n; ++i) out.f32(i < cam.depth.size() ? cam.depth[i] : 0.0f);
    for (std::size_t i = 0; i < n; ++i) out.i64(i < cam.track_ids.size() ? cam.track_ids[i] : -1);
  }
  out.u8(kf.imu_from_previous ? 1 : 0);
  if (kf.imu_from_previous) write_preintegration(out, *kf.imu_from_previous);
  write_global_descriptor(out, kf.unified_descriptor);
}

std::unique_ptr<KeyFrame> read_keyframe(ByteReader& in, std::size_t num_cameras) {
  auto kf = std::make_unique<KeyFrame>();
  kf->id = in.i64();
  in.set_context("keyframe " + std::to_string(kf->id));
  kf->t_ns = in.i64();
  kf->T_w_b = read_se3(in, "T_w_b");
  kf->v_w = read_vec3(in);
  kf->bias = read_bias(in);
  kf->previous = in.i64();
  kf->next = in.i64();
  kf->fixed = in.flag();
  const std::size_t cameras = in.u32();
  if (cameras != num_cameras) {
    in.fail("has " + std::to_string(cameras) + " cameras, the map's rig " + std::to_string(num_cameras));
  }
  kf->cameras.resize(cameras);
  for (KeyFrameCamera& cam : kf->cameras) {
    cam.features = read_feature_set(in);
    const std::size_t n = cam.features.keypoints.size();
    if (n > in.remaining() / 20) in.fail("the keypoint side arrays are truncated");
    cam.point_ids.resize(n);
    cam.depth.resize(n);
    cam.track_ids.resize(n);
    for (MapPointId& id : cam.point_ids) id = in.i64();
    for (float& d : cam.depth) {
      d = in.f32();
      if (!std::isfinite(d) || d < 0.0f) in.fail("a keypoint depth is " + std::to_string(d) + " (0 = none, else > 0 m)");
    }
    for (int64_t& id : cam.track_ids) id = in.i64();
  }
  if (in.flag()) kf->imu_from_previous = read_preintegration(in);
  kf->unified_descriptor = read_global_descriptor(in);
  return kf;
}

void write_point(ByteWriter& out, const MapPoint& p,
                 const std::vector<PointObservation>& observations) {
  if (!p.P_w.allFinite()) throw Error("map point " + std::to_string(p.id) + " has a non-finite position");
  out.i64(p.id);
  write_vec3(out, p.P_w);
  out.u32(static_cast<uint32_t>(observations.size()));
  for (const PointObservation& o : observations) {
    out.i64(o.keyframe);
    out.i32(o.camera);
    out.i32(o.keypoint);
  }
  write_mat(out, p.descriptor, "map point descriptor");
  write_vec3(out, p.normal_w);
  out.f64(p.min_distance);
  out.f64(p.max_distance);
  out.i64(p.first_keyframe);
  out.i32(p.visible);
  out.i32(p.found);
}

std::unique_ptr<MapPoint> read_point(ByteReader& in, RowArena& descriptors) {
  auto p = std::make_unique<MapPoint>();
  p->id = in.i64();
  in.set_context("map point " + std::to_string(p->id));
  p->P_w = read_vec3(in);
  if (!p->P_w.allFinite()) in.fail("the position is not finite");
  const std::size_t n = in.count(kObservationBytes, "observations");
  p->observations.resize(n);
  for (PointObservation& o : p->observations) {
    o.keyframe = in.i64();
    o.camera = in.i32();
    o.keypoint = in.i32();
  }
  p->descriptor = read_mat_into(in, "map point descriptor", &descriptors);
  p->normal_w = read_vec3(in);
  p->min_distance = in.f64();
  p->max_distance = in.f64();
  if (!p->normal_w.allFinite()) in.fail("the viewing direction is not finite");
  if (!std::isfinite(p->min_distance) || !std::isfinite(p->max_distance) || p->min_distance < 0.0 ||
      p->min_distance > p->max_distance) {
    in.fail("the distance range [" + std::to_string(p->min_distance) + ", " + std::to_string(p->max_distance) +
            "] is not finite, negative or inverted");
  }
  p->first_keyframe = in.i64();
  p->visible = in.i32();
  p->found = in.i32();
  return p;
}

}  // namespace map_io
}  // namespace geoflow
