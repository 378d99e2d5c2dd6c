// Rendered multi-camera keyframes for the place-recognition tests: room-rig3-fisheye views at
// half resolution (images and range cached under GEOFLOW_BINARY_DIR/test_data/loop), ORB
// features, map points from the rendered range, and a small vocabulary trained on another room.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "features/keypoint_grid.h"
#include "features/matcher.h"
#include "features/orb/orb_frontend.h"
#include "features/orb/vocabulary_io.h"
#include "features/orb/vocabulary_training.h"
#include "loop/unified_descriptor.h"
#include "map/map.h"
#include "sim/render.h"
#include "sim/sequence_presets.h"
#include "sim/texture.h"

namespace geoflow::test {

constexpr double kPi = 3.14159265358979323846;
constexpr double kViewScale = 0.5;
// Vocabulary: k = 10, L = 5; the direct index 3 levels above the words (level 2, 100 nodes).
constexpr int kDirectLevelsUp = 3;

inline SE3 body_pose(double x, double y, double z, double yaw, double pitch = 0.0) {
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  return SE3(R, Eigen::Vector3d(x, y, z));
}

inline std::filesystem::path loop_cache_dir() {
  const std::filesystem::path dir = std::filesystem::path(GEOFLOW_BINARY_DIR) / "test_data" / "loop";
  std::filesystem::create_directories(dir);
  return dir;
}

// Writes via a per-process temporary and a rename, so parallel test processes never read a
// half-written file.
inline void write_atomically(const std::filesystem::path& path,
                             const std::function<void(const std::string&)>& write) {
  const std::string tmp = path.string() + ".tmp" + std::to_string(::getpid());
  write(tmp);
  std::filesystem::rename(tmp, path);
}

// Views of one room world (the room-rig3-fisheye preset with that seed) through the preset's
// three fisheyes at half resolution. Textures and renderer are built on the first cache miss.
class FisheyeViews {
 public:
  struct View {
    cv::Mat image;  // CV_8UC1
    cv::Mat range;  // CV_32F metres along the ray, 0 = none
  };

  explicit FisheyeViews(uint64_t world_seed) : seed_(world_seed), spec_(make_spec(world_seed)) {}

  const Rig& rig() const { return spec_.rig; }
  const World& world() const { return spec_.world; }

  View view(std::size_t camera, const SE3& T_w_b, bool black, uint64_t noise_seed) const {
    std::ostringstream key;
    key.precision(12);
    key << "v1 " << seed_ << " " << camera << " " << black << " " << noise_seed << " " << kViewScale << " "
        << T_w_b.matrix().format(Eigen::IOFormat(12));
    char name[64];
    std::snprintf(name, sizeof(name), "view_%016zx", std::hash<std::string>()(key.str()));
    const std::filesystem::path png = loop_cache_dir() / (std::string(name) + ".png");
    const std::filesystem::path raw = loop_cache_dir() / (std::string(name) + ".range");
    View v;
    if (std::filesystem::exists(png) && std::filesystem::exists(raw)) {
      v.image = cv::imread(png.string(), cv::IMREAD_GRAYSCALE);
      v.range = read_range(raw.string(), v.image.rows, v.image.cols);
      if (!v.image.empty() && !v.range.empty()) return v;
    }
    CameraLighting lighting;
    lighting.black = black;
    const RenderedView r = renderer().render(camera, T_w_b, lighting, noise_seed, true, DepthKind::kRange);
    v.image = r.image;
    v.range = r.depth_m;
    write_atomically(png, [&](const std::string& tmp) {
      cv::imwrite(tmp + ".png", v.image);
      std::filesystem::rename(tmp + ".png", tmp);
    });
    write_atomically(raw, [&](const std::string& tmp) {
      std::ofstream out(tmp, std::ios::binary);
      out.write(reinterpret_cast<const char*>(v.range.ptr<float>()),
                static_cast<std::streamsize>(v.range.total() * sizeof(float)));
    });
    return v;
  }

  // Where camera k's pixels unproject, eroded so that no ORB patch reaches the image circle.
  const cv::Mat& mask(std::size_t camera) const {
    if (masks_.empty()) masks_.resize(spec_.rig.size());
    cv::Mat& cached = masks_.at(camera);
    if (!cached.empty()) return cached;
    const CameraModel& m = spec_.rig.model(camera);
    cv::Mat mask(m.height(), m.width(), CV_8UC1);
    for (int y = 0; y < m.height(); ++y) {
      for (int x = 0; x < m.width(); ++x) {
        Eigen::Vector3d b;
        mask.at<uint8_t>(y, x) = m.unproject(Eigen::Vector2d(x, y), &b) ? 255 : 0;
      }
    }
    cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 10);
    cached = mask;
    return cached;
  }

 private:
  static SequenceSpec make_spec(uint64_t seed) {
    SequenceOptions o;
    o.seed = seed;
    o.image_scale = kViewScale;
    o.texels_per_metre = 200.0;
    return make_sequence_preset("room-rig3-fisheye", o);
  }
  static cv::Mat read_range(const std::string& path, int rows, int cols) {
    if (rows <= 0 || cols <= 0) return cv::Mat();
    cv::Mat m(rows, cols, CV_32F);
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(m.ptr<float>()), static_cast<std::streamsize>(m.total() * sizeof(float)));
    return in.gcount() == static_cast<std::streamsize>(m.total() * sizeof(float)) ? m : cv::Mat();
  }
  const RigRenderer& renderer() const {
    if (!renderer_) {
      textures_ = std::make_unique<SceneTextures>(spec_.world, spec_.textures);
      RenderOptions o = spec_.render;
      o.threads = 2;
      renderer_ = std::make_unique<RigRenderer>(spec_.world, *textures_, spec_.rig, o);
    }
    return *renderer_;
  }

  uint64_t seed_;
  SequenceSpec spec_;
  mutable std::unique_ptr<SceneTextures> textures_;
  mutable std::unique_ptr<RigRenderer> renderer_;
  mutable std::vector<cv::Mat> masks_;
};

inline OrbFrontend make_orb() {
  OrbOptions o;
  o.max_keypoints = 600;
  o.levels = 6;
  return OrbFrontend(o);
}

// Per-camera ORB features of one multi-frame (camera `black_camera` rendered black, -1: none).
inline std::vector<FeatureSet> extract_views(const FisheyeViews& views, const OrbFrontend& orb,
                                             const SE3& T_w_b, int black_camera, uint64_t noise_seed,
                                             std::vector<FisheyeViews::View>* rendered = nullptr) {
  std::vector<FeatureSet> out(views.rig().size());
  for (std::size_t k = 0; k < views.rig().size(); ++k) {
    const FisheyeViews::View v =
        views.view(k, T_w_b, static_cast<int>(k) == black_camera, noise_seed * 10 + k);
    orb.extract(v.image, views.mask(k), &out[k]);
    if (rendered) rendered->push_back(v);
  }
  return out;
}

// k = 10, L = 5 vocabulary from 24 multi-frames of another room (seed 101), cached.
inline const Vocabulary& test_vocabulary() {
  static const Vocabulary* vocabulary = [] {
    const std::filesystem::path path = loop_cache_dir() / "vocabulary_room101_k10_L5_v1.bin";
    if (std::filesystem::exists(path)) return new Vocabulary(load_vocabulary_binary(path.string()));
    const FisheyeViews training(101);
    const OrbFrontend orb = make_orb();
    std::vector<std::vector<BinaryDescriptor>> images;
    for (int i = 0; i < 24; ++i) {
      const double a = 2.0 * kPi * i / 24;
      const SE3 pose =
          body_pose(2.0 * std::cos(a), 1.2 * std::sin(a), 1.3 + 0.1 * (i % 3), a + (i % 2 ? 0.8 : -0.5));
      for (const FeatureSet& f : extract_views(training, orb, pose, -1, 5000 + static_cast<uint64_t>(i))) {
        images.push_back(binary_descriptors_from_mat(f.descriptors));
      }
    }
    VocabularyTrainingOptions o;
    o.branching = 10;
    o.levels = 5;
    o.seed = 5;
    o.threads = 2;
    auto* v = new Vocabulary(train_vocabulary(images, o).vocabulary);
    write_atomically(path, [&](const std::string& tmp) { save_vocabulary_binary(tmp, *v); });
    return v;
  }();
  return *vocabulary;
}

struct PassPose {
  SE3 T_w_b;  // in the rendered world
  int64_t t_ns = 0;
};

// Adds one pass of keyframes to the map, placed by T_map_world (another world can sit elsewhere
// in the same map). Map points come from the rendered range at each keypoint and are
// associated, by projection (3 px, consistent range) and descriptor (<= 50 bits), with the
// points of the pass's previous two keyframes: consecutive keyframes become covisible, other
// passes do not share points (as before a loop is closed).
inline std::vector<KeyFrameId> add_pass(Map* map, const FisheyeViews& views, const OrbFrontend& orb,
                                        const Vocabulary& vocabulary, const std::vector<PassPose>& poses,
                                        const SE3& T_map_world, int black_camera, uint64_t noise_seed) {
  const Rig& rig = views.rig();
  std::vector<KeyFrameId> ids;
  for (std::size_t n = 0; n < poses.size(); ++n) {
    std::vector<FisheyeViews::View> rendered;
    std::vector<FeatureSet> features =
        extract_views(views, orb, poses[n].T_w_b, black_camera, noise_seed + n, &rendered);
    auto kf = std::make_unique<KeyFrame>();
    kf->t_ns = poses[n].t_ns;
    kf->T_w_b = T_map_world * poses[n].T_w_b;
    const std::vector<KeyFrameId> previous(
        ids.end() - std::min<std::ptrdiff_t>(2, static_cast<std::ptrdiff_t>(ids.size())), ids.end());
    const std::vector<MapPointId> recent = map->points_seen_by(previous);
    std::vector<std::vector<Eigen::Vector3d>> new_points(rig.size());
    for (std::size_t k = 0; k < rig.size(); ++k) {
      KeyFrameCamera cam;
      cam.features = features[k];
      cam.resize_associations();
      const cv::Mat& range = rendered[k].range;
      const KeypointGrid grid(cam.features.keypoints, range.cols, range.rows);
      std::set<int> taken;
      for (MapPointId pid : recent) {
        const MapPoint* p = map->point(pid);
        Eigen::Vector2d uv;
        if (!rig.project(k, kf->T_w_b, p->P_w, &uv) || !rig.model(k).in_image(uv, 2.0)) continue;
        const int x = static_cast<int>(std::lround(uv.x())), y = static_cast<int>(std::lround(uv.y()));
        const double predicted = (p->P_w - kf->T_w_b * rig.T_b_c(k).translation()).norm();
        if (std::abs(range.at<float>(y, x) - predicted) > 0.03 * predicted) continue;  // occluded
        int best = -1;
        double best_d = 51.0;
        for (int i : grid.query(uv.cast<float>(), 3.0f)) {
          if (taken.count(i)) continue;
          const double d =
              descriptor_distance(DescriptorKind::kBinary256, p->descriptor, cam.features.descriptors.row(i));
          if (d < best_d) {
            best_d = d;
            best = i;
          }
        }
        if (best < 0) continue;
        taken.insert(best);
        cam.point_ids[static_cast<std::size_t>(best)] = pid;
      }
      new_points[k].assign(cam.size(), Eigen::Vector3d::Constant(std::nan("")));
      for (std::size_t i = 0; i < cam.size(); ++i) {
        if (cam.point_ids[i] != kNoMapPoint) continue;
        const Eigen::Vector2f& uv = cam.features.keypoints[i].uv;
        const int x = static_cast<int>(std::lround(uv.x())), y = static_cast<int>(std::lround(uv.y()));
        if (x < 1 || y < 1 || x >= range.cols - 1 || y >= range.rows - 1) continue;
        double lo = 1e9, hi = 0.0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            lo = std::min(lo, static_cast<double>(range.at<float>(y + dy, x + dx)));
            hi = std::max(hi, static_cast<double>(range.at<float>(y + dy, x + dx)));
          }
        if (!(lo > 0.1) || hi > 1.03 * lo) continue;  // no surface or a depth edge
        Eigen::Vector3d bearing;
        if (!rig.model(k).unproject(uv.cast<double>(), &bearing)) continue;
        new_points[k][i] = kf->T_w_b * (rig.T_b_c(k) * (bearing.normalized() * range.at<float>(y, x)));
      }
      kf->cameras.push_back(std::move(cam));
    }
    compute_keyframe_descriptors(vocabulary, kf.get(), kDirectLevelsUp);
    const KeyFrameId id = map->add_keyframe(std::move(kf));
    for (std::size_t k = 0; k < rig.size(); ++k) {
      for (std::size_t i = 0; i < new_points[k].size(); ++i) {
        if (!new_points[k][i].allFinite()) continue;
        auto p = std::make_unique<MapPoint>();
        p->P_w = new_points[k][i];
        p->observations.push_back({id, static_cast<int>(k), static_cast<int>(i)});
        map->add_point(std::move(p));
      }
    }
    ids.push_back(id);
  }
  return ids;
}

}  // namespace geoflow::test
