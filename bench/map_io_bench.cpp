// Map persistence timings: save_map and load_map of a synthetic map of 1000 keyframes (stereo
// rig, 500 ORB keypoints per camera, 40 IMU steps per keyframe edge, points seen by 2-6
// keyframes), with the file size per keyframe. Single-threaded; the file goes to the temp dir.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "camera/camera_factory.h"
#include "map/map_io.h"

namespace geoflow {
namespace {

Rig bench_rig() {
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 752, 480, {458.654, 457.296, 367.215, 248.375},
                                            {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}),
                  SE3(Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5), Eigen::Vector3d(-0.02, -0.06, 0.01))});
  rig.add_camera({"cam1", make_camera_model("pinhole-radtan", 752, 480, {457.587, 456.134, 379.999, 255.238},
                                            {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05}),
                  SE3(Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5), Eigen::Vector3d(-0.02, 0.05, 0.01))});
  return rig;
}

struct BenchMap {
  Rig rig = bench_rig();
  std::unique_ptr<Map> map;
  std::string path;
  std::size_t bytes = 0;
};

std::unique_ptr<Map> make_bench_map(const Rig& rig, int num_keyframes, int keypoints, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> byte(0, 255);
  auto map = std::make_unique<Map>();
  map->set_rig(std::make_shared<const Rig>(rig));
  const ImuNoise noise;
  for (int k = 0; k < num_keyframes; ++k) {
    auto kf = std::make_unique<KeyFrame>();
    kf->t_ns = static_cast<int64_t>(k) * 200'000'000;
    kf->T_w_b = SE3(Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)), Eigen::Vector3d(0.1 * k, u(rng), u(rng)));
    kf->v_w = Eigen::Vector3d(u(rng), u(rng), u(rng));
    kf->cameras.resize(rig.size());
    for (KeyFrameCamera& cam : kf->cameras) {
      FeatureSet& f = cam.features;
      f.levels = 8;
      f.scale_factor = 1.2f;
      f.image_width = 752;
      f.image_height = 480;
      f.descriptors.create(keypoints, 32, CV_8U);
      for (int i = 0; i < keypoints; ++i) {
        Keypoint kp;
        kp.uv = Eigen::Vector2f(static_cast<float>(376 + 370 * u(rng)), static_cast<float>(240 + 230 * u(rng)));
        kp.octave = i % 8;
        kp.scale = std::pow(1.2f, static_cast<float>(kp.octave));
        kp.angle = static_cast<float>(180 + 179 * u(rng));
        kp.response = static_cast<float>(50 + 40 * u(rng));
        f.keypoints.push_back(kp);
        for (int b = 0; b < 32; ++b) f.descriptors.at<uint8_t>(i, b) = static_cast<uint8_t>(byte(rng));
      }
      // A bag-of-words vector of about one word per keypoint, with its direct index.
      for (int i = 0; i < keypoints; ++i) {
        const uint32_t word = static_cast<uint32_t>(rng() % 1'000'000);
        f.global.bow[word] += 1.0 / keypoints;
        f.global.bow_features[word / 10000].push_back(i);  // <= 100 nodes, as DBoW's level 4
      }
      cam.resize_associations();
    }
    if (k > 0) {
      PreintegratedImu imu(ImuBias{}, noise);
      ImuSamples samples;
      for (int64_t t = kf->t_ns - 205'000'000; t <= kf->t_ns + 5'000'000; t += 5'000'000) {
        samples.push_back({t, Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)),
                           Eigen::Vector3d(u(rng), u(rng), 9.81 + u(rng))});
      }
      imu.add_samples(samples, kf->t_ns - 200'000'000, kf->t_ns);
      kf->imu_from_previous = std::move(imu);
    }
    map->add_keyframe(std::move(kf));
  }
  // Half the keypoints get a point; each point is seen by 2-6 consecutive keyframes.
  const std::vector<KeyFrameId> ids = map->keyframe_ids();
  for (int k = 0; k < num_keyframes; ++k) {
    for (std::size_t c = 0; c < rig.size(); ++c) {
      for (int i = 0; i < keypoints; i += 2) {
        KeyFrame& kf = *map->keyframe(ids[static_cast<std::size_t>(k)]);
        if (kf.cameras[c].point_ids[static_cast<std::size_t>(i)] != kNoMapPoint) continue;
        auto p = std::make_unique<MapPoint>();
        p->P_w = Eigen::Vector3d(10 * u(rng), 10 * u(rng), 3 * u(rng));
        const int span = 2 + static_cast<int>(rng() % 5);
        for (int j = k; j < std::min(num_keyframes, k + span); ++j) {
          const int keypoint = j == k ? i : 2 * static_cast<int>(rng() % static_cast<uint64_t>(keypoints / 2));
          if (map->keyframe(ids[static_cast<std::size_t>(j)])->cameras[c].point_ids[static_cast<std::size_t>(keypoint)] ==
              kNoMapPoint) {
            p->observations.push_back({ids[static_cast<std::size_t>(j)], static_cast<int>(c), keypoint});
          }
        }
        map->add_point(std::move(p));
      }
    }
  }
  return map;
}

const BenchMap& bench_map() {
  static const BenchMap data = [] {
    BenchMap d;
    d.map = make_bench_map(d.rig, 1000, 500, 1);
    d.path = (std::filesystem::temp_directory_path() / "geoflow_map_io_bench.gfmap").string();
    save_map(d.path, *d.map, d.rig);
    d.bytes = std::filesystem::file_size(d.path);
    return d;
  }();
  return data;
}

void add_counters(benchmark::State& state, const BenchMap& d) {
  state.counters["keyframes"] = static_cast<double>(d.map->num_keyframes());
  state.counters["points"] = static_cast<double>(d.map->num_points());
  state.counters["MB"] = static_cast<double>(d.bytes) / 1e6;
  state.counters["kB_per_keyframe"] = static_cast<double>(d.bytes) / 1e3 / static_cast<double>(d.map->num_keyframes());
}

void BM_SaveMap(benchmark::State& state) {
  const BenchMap& d = bench_map();
  for (auto _ : state) save_map(d.path, *d.map, d.rig);
  add_counters(state, d);
}
BENCHMARK(BM_SaveMap)->Unit(benchmark::kMillisecond);

void BM_LoadMap(benchmark::State& state) {
  const BenchMap& d = bench_map();
  for (auto _ : state) {
    std::unique_ptr<Map> loaded = load_map(d.path, d.rig);
    benchmark::DoNotOptimize(loaded.get());
    state.PauseTiming();  // freeing the loaded map is not part of loading it
    loaded.reset();
    state.ResumeTiming();
  }
  add_counters(state, d);
}
BENCHMARK(BM_LoadMap)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace geoflow

BENCHMARK_MAIN();
