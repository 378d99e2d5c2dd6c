// Writes the binary seeds of the map and vocabulary fuzz targets (fuzz/corpus/map, .../vocabulary)
// from small objects built here, so the committed seeds can be regenerated after a format change:
//   build-asan/fuzz/fuzz_write_seeds fuzz/corpus
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "features/orb/vocabulary_io.h"
#include "fuzz/fuzz_rig.h"
#include "map/map_io.h"

namespace {

using namespace geoflow;

// Two keyframes of 4 keypoints each and 2 points seen by both.
std::unique_ptr<Map> two_keyframe_map(const Rig& rig) {
  auto map = std::make_unique<Map>();
  map->set_rig(std::make_shared<const Rig>(rig));
  std::vector<KeyFrameId> ids;
  for (int k = 0; k < 2; ++k) {
    auto kf = std::make_unique<KeyFrame>();
    kf->t_ns = 1'000'000'000 + k * 100'000'000;
    kf->T_w_b = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * k, 0.0, 0.0));
    kf->cameras.resize(1);
    FeatureSet& f = kf->cameras[0].features;
    f.levels = 8;
    f.scale_factor = 1.2f;
    f.image_width = 752;
    f.image_height = 480;
    f.descriptors = cv::Mat(4, 32, CV_8U, cv::Scalar(k + 1));
    for (int i = 0; i < 4; ++i) {
      Keypoint kp;
      kp.uv = Eigen::Vector2f(100.0f + 60.0f * i, 200.0f + 10.0f * k);
      kp.octave = i % 2;
      kp.scale = std::pow(1.2f, static_cast<float>(kp.octave));
      f.keypoints.push_back(kp);
    }
    kf->cameras[0].resize_associations();
    kf->cameras[0].depth[0] = 2.5f;
    ids.push_back(map->add_keyframe(std::move(kf)));
  }
  for (int p = 0; p < 2; ++p) {
    auto point = std::make_unique<MapPoint>();
    point->P_w = Eigen::Vector3d(p, 1.0, 5.0);
    const MapPointId pid = map->add_point(std::move(point));
    for (KeyFrameId id : ids) map->add_observation(pid, id, 0, p);
    MapPoint* q = map->point(pid);
    q->descriptor = cv::Mat(1, 32, CV_8U, cv::Scalar(7));
    q->normal_w = Eigen::Vector3d(0.0, 0.0, 1.0);
    q->min_distance = 1.0;
    q->max_distance = 10.0;
  }
  return map;
}

// k = 2, L = 2: two inner nodes with two leaves each (ORBvoc.txt layout, docs/vocabulary.md).
std::string small_vocabulary_text() {
  std::string text = "2 2 0 0\n";
  const char* nodes[] = {"0 0", "0 0", "1 1", "1 1", "2 1", "2 1"};
  for (int n = 0; n < 6; ++n) {
    text += nodes[n];
    for (int b = 0; b < 32; ++b) text += " " + std::to_string((n * 37 + b * 11) % 256);
    text += n < 2 ? " 0\n" : " 0.5\n";
  }
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " CORPUS_DIR\n";
    return 1;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir / "map");
  std::filesystem::create_directories(dir / "vocabulary");
  const Rig rig = fuzz::fuzz_rig();
  save_map((dir / "map" / "two_keyframes.map").string(), *two_keyframe_map(rig), rig);
  Map empty;
  empty.set_rig(std::make_shared<const Rig>(rig));
  save_map((dir / "map" / "empty.map").string(), empty, rig);
  const std::string text = small_vocabulary_text();
  std::ofstream((dir / "vocabulary" / "small.txt").string(), std::ios::binary) << text;
  const Vocabulary vocabulary = parse_vocabulary_text(text, "small.txt");
  std::ofstream((dir / "vocabulary" / "small.bin").string(), std::ios::binary) << vocabulary_to_binary(vocabulary);
  return 0;
}
