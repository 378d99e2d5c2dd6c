#include "map/map_io.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "map/binary_stream.h"
#include "map/map_file_bytes.h"
#include "map/rig_fingerprint.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------- test map

SE3 pose(double yaw, double pitch, const Eigen::Vector3d& t) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY());
  return SE3(q, t);
}

Rig make_rig(double fx0 = 458.654) {
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 752, 480, {fx0, 457.296, 367.215, 248.375},
                                            {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}),
                  pose(-M_PI / 2, 0.01, Eigen::Vector3d(-0.0216, -0.0647, 0.0098))});
  rig.add_camera({"cam1", make_camera_model("pinhole-radtan", 752, 480, {457.587, 456.134, 379.999, 255.238},
                                            {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05}),
                  pose(-M_PI / 2 + 0.02, -0.01, Eigen::Vector3d(-0.0198, 0.0453, 0.0078))});
  rig.add_camera({"cam2", make_camera_model("kannala-brandt", 640, 512, {300.1, 299.8, 320.2, 255.9},
                                            {0.01, -0.002, 0.0005, -0.0001}),
                  pose(M_PI / 2, 0.3, Eigen::Vector3d(0.05, 0.0, -0.02))});
  return rig;
}

ImuSamples make_imu(int64_t t0, int64_t t1, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  ImuSamples samples;
  // 200 Hz with a little jitter, covering [t0, t1] so no extrapolation is needed.
  for (int64_t t = t0 - 3'000'000; t <= t1 + 5'000'000; t += 5'000'000 + static_cast<int64_t>(n(rng) * 1e4)) {
    samples.push_back({t, Eigen::Vector3d(0.1 * n(rng), 0.2 + 0.05 * n(rng), -0.1 * n(rng)),
                       Eigen::Vector3d(0.3 * n(rng), 0.1 * n(rng), 9.81 + 0.2 * n(rng))});
  }
  return samples;
}

std::unique_ptr<KeyFrame> make_keyframe(int64_t t_ns, std::size_t cameras, int keypoints, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto kf = std::make_unique<KeyFrame>();
  kf->t_ns = t_ns;
  // General rotations: about a third of them are not left unchanged by normalising once more.
  kf->T_w_b = SE3(Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)),
                  Eigen::Vector3d(1e-9 * static_cast<double>(t_ns % 1'000'000'000'000), u(rng), 0.1 * u(rng)));
  kf->v_w = Eigen::Vector3d(u(rng), u(rng), u(rng));
  kf->bias.b_g = 1e-3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  kf->bias.b_a = 1e-2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  kf->cameras.resize(cameras);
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
      kp.octave = i % 4;
      kp.scale = std::pow(1.2f, static_cast<float>(kp.octave));
      kp.angle = static_cast<float>(180 + 179 * u(rng));
      kp.response = static_cast<float>(50 + 40 * u(rng));
      f.keypoints.push_back(kp);
      for (int b = 0; b < 32; ++b) f.descriptors.at<uint8_t>(i, b) = static_cast<uint8_t>(byte(rng));
    }
    for (int w = 0; w < 12; ++w) f.global.bow[static_cast<uint32_t>(byte(rng) * 37 + w)] = 0.1 + 0.05 * u(rng);
    for (int node = 0; node < 5; ++node) {
      std::vector<int>& idx = f.global.bow_features[static_cast<uint32_t>(1000 + node * 3)];
      for (int i = node; i < keypoints; i += 7) idx.push_back(i);
    }
    cam.resize_associations();
    for (int i = 0; i < keypoints; ++i) {
      cam.depth[static_cast<std::size_t>(i)] = i % 3 == 0 ? static_cast<float>(2.0 + u(rng)) : 0.0f;
      cam.track_ids[static_cast<std::size_t>(i)] = i % 5 == 0 ? -1 : 100000 + t_ns / 1000000 + i;
    }
  }
  kf->unified_descriptor.dense = Eigen::VectorXf::Random(16).normalized();
  for (int w = 0; w < 6; ++w) kf->unified_descriptor.bow[static_cast<uint32_t>(w * 11)] = 0.2 * (w + 1);
  return kf;
}

// A map with several cameras, IMU pre-integrations (with and without a time range, some merged by
// culling), descriptors, bag-of-words vectors, culled keyframes and points, replaced points.
std::unique_ptr<Map> make_map(const Rig& rig, int num_keyframes, int keypoints, uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto map = std::make_unique<Map>();
  map->set_rig(std::make_shared<const Rig>(rig));
  const ImuNoise noise;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<KeyFrameId> kfs;
  for (int k = 0; k < num_keyframes; ++k) {
    const int64_t t = 1'400'000'000'000'000'000 + static_cast<int64_t>(k) * 200'000'000 + k * 37;
    auto kf = make_keyframe(t, rig.size(), keypoints, rng);
    if (k > 0) {
      const int64_t t_prev = map->keyframe(kfs.back())->t_ns;
      PreintegratedImu imu(map->keyframe(kfs.back())->bias, noise);
      if (k == 3) {
        // Fed step by step: no time range.
        for (int s = 0; s < 20; ++s) imu.integrate(0.01, Eigen::Vector3d(0.1, 0.01 * s, 0.0), Eigen::Vector3d(0.0, 0.2, 9.8));
      } else {
        const ImuSamples samples = make_imu(t_prev, t, rng);
        const int64_t mid = t_prev + (t - t_prev) / 3;
        imu.add_samples(samples, t_prev, mid);  // two contiguous pieces
        imu.add_samples(samples, mid, t);
      }
      kf->imu_from_previous = std::move(imu);
    }
    kfs.push_back(map->add_keyframe(std::move(kf)));
  }
  map->keyframe(kfs.front())->fixed = true;
  // Points seen by 2-5 consecutive keyframes, one keypoint per keyframe camera.
  const int num_points = num_keyframes * keypoints / 2;
  for (int p = 0; p < num_points; ++p) {
    auto point = std::make_unique<MapPoint>();
    point->P_w = Eigen::Vector3d(5 * u(rng), 5 * u(rng), 2 * u(rng));
    const MapPointId pid = map->add_point(std::move(point));
    const int first = static_cast<int>(rng() % static_cast<uint64_t>(num_keyframes));
    const int span = 2 + static_cast<int>(rng() % 4);
    for (int k = first; k < std::min(num_keyframes, first + span); ++k) {
      const int camera = static_cast<int>(rng() % rig.size());
      const int keypoint = static_cast<int>(rng() % static_cast<uint64_t>(keypoints));
      const KeyFrame* kf = map->keyframe(kfs[static_cast<std::size_t>(k)]);
      if (kf->cameras[static_cast<std::size_t>(camera)].point_ids[static_cast<std::size_t>(keypoint)] != kNoMapPoint) continue;
      map->add_observation(pid, kfs[static_cast<std::size_t>(k)], camera, keypoint);
    }
    map->point(pid)->visible = 3 + p % 7;
    map->point(pid)->found = 1 + p % 3;
  }
  // Culling and fusion: bad keyframes and points stay in the map but are not saved.
  map->erase_keyframe(kfs[2]);
  map->erase_keyframe(kfs[static_cast<std::size_t>(num_keyframes / 2)]);
  map->erase_point(1);
  map->erase_point(7);
  map->replace_point(3, 4);
  return map;
}

// ---------------------------------------------------------------- helpers

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "geoflow_map_io_test";
  fs::create_directories(dir);
  return (dir / name).string();
}

using test::get_u64;
using test::put_u32;
using test::read_bytes;
using test::reseal;
using test::SectionSpan;
using test::sections_of;
using test::write_bytes;

std::string load_error(const std::string& path, const Rig& rig) {
  try {
    load_map(path, rig);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    return e.message();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "loading " << path << " did not throw";
  return "";
}

void expect_consistent(const Map& map) {
  for (const auto& [pid, p] : map.all_points()) {
    for (const PointObservation& o : p->observations) {
      const KeyFrame* kf = map.keyframe(o.keyframe);
      ASSERT_NE(kf, nullptr);
      EXPECT_FALSE(kf->bad);
      EXPECT_EQ(kf->cameras[static_cast<std::size_t>(o.camera)].point_ids[static_cast<std::size_t>(o.keypoint)], pid);
    }
  }
  for (const auto& [kid, kf] : map.all_keyframes()) {
    for (int c = 0; c < static_cast<int>(kf->cameras.size()); ++c) {
      const KeyFrameCamera& cam = kf->cameras[static_cast<std::size_t>(c)];
      for (int i = 0; i < static_cast<int>(cam.point_ids.size()); ++i) {
        const MapPointId pid = cam.point_ids[static_cast<std::size_t>(i)];
        if (pid == kNoMapPoint) continue;
        const MapPoint* p = map.point(pid);
        ASSERT_NE(p, nullptr);
        const PointObservation o{kid, c, i};
        EXPECT_NE(std::find(p->observations.begin(), p->observations.end(), o), p->observations.end());
      }
    }
  }
}

bool same_mat(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.rows != b.rows || a.cols != b.cols) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), static_cast<std::size_t>(a.cols) * a.elemSize()) != 0) return false;
  }
  return true;
}

void expect_same_global(const GlobalDescriptor& a, const GlobalDescriptor& b) {
  EXPECT_EQ(a.bow, b.bow);
  EXPECT_EQ(a.bow_features, b.bow_features);
  ASSERT_EQ(a.dense.size(), b.dense.size());
  EXPECT_TRUE(a.dense == b.dense);
}

// The loaded map has exactly the good content of the saved one.
void expect_same_map(const Map& saved, const Map& loaded) {
  EXPECT_EQ(loaded.keyframe_ids(), saved.keyframe_ids());
  EXPECT_EQ(loaded.point_ids(), saved.point_ids());
  EXPECT_EQ(loaded.all_keyframes().size(), saved.num_keyframes());  // culled ones are not saved
  EXPECT_EQ(loaded.all_points().size(), saved.num_points());
  EXPECT_EQ(loaded.next_keyframe_id(), saved.next_keyframe_id());
  EXPECT_EQ(loaded.next_point_id(), saved.next_point_id());
  for (KeyFrameId id : saved.keyframe_ids()) {
    SCOPED_TRACE("keyframe " + std::to_string(id));
    const KeyFrame& a = *saved.keyframe(id);
    const KeyFrame& b = *loaded.keyframe(id);
    EXPECT_EQ(b.id, a.id);
    EXPECT_EQ(b.t_ns, a.t_ns);
    EXPECT_LT((b.T_w_b.quaternion().coeffs() - a.T_w_b.quaternion().coeffs()).norm(), 1e-15);
    EXPECT_TRUE(b.T_w_b.translation() == a.T_w_b.translation());
    EXPECT_TRUE(b.v_w == a.v_w);
    EXPECT_TRUE(b.bias.b_g == a.bias.b_g && b.bias.b_a == a.bias.b_a);
    EXPECT_EQ(b.previous, a.previous);
    EXPECT_EQ(b.next, a.next);
    EXPECT_EQ(b.fixed, a.fixed);
    EXPECT_FALSE(b.bad);
    ASSERT_EQ(b.cameras.size(), a.cameras.size());
    for (std::size_t c = 0; c < a.cameras.size(); ++c) {
      const FeatureSet &fa = a.cameras[c].features, &fb = b.cameras[c].features;
      ASSERT_EQ(fb.keypoints.size(), fa.keypoints.size());
      for (std::size_t i = 0; i < fa.keypoints.size(); ++i) {
        EXPECT_TRUE(fb.keypoints[i].uv == fa.keypoints[i].uv);
        EXPECT_EQ(fb.keypoints[i].octave, fa.keypoints[i].octave);
        EXPECT_EQ(fb.keypoints[i].scale, fa.keypoints[i].scale);
        EXPECT_EQ(fb.keypoints[i].angle, fa.keypoints[i].angle);
        EXPECT_EQ(fb.keypoints[i].response, fa.keypoints[i].response);
      }
      EXPECT_TRUE(same_mat(fa.descriptors, fb.descriptors));
      EXPECT_EQ(fb.kind, fa.kind);
      expect_same_global(fa.global, fb.global);
      EXPECT_EQ(fb.image_width, fa.image_width);
      EXPECT_EQ(fb.image_height, fa.image_height);
      EXPECT_EQ(fb.levels, fa.levels);
      EXPECT_EQ(fb.scale_factor, fa.scale_factor);
      EXPECT_EQ(b.cameras[c].point_ids, a.cameras[c].point_ids);
      EXPECT_EQ(b.cameras[c].depth, a.cameras[c].depth);
      EXPECT_EQ(b.cameras[c].track_ids, a.cameras[c].track_ids);
    }
    ASSERT_EQ(b.imu_from_previous.has_value(), a.imu_from_previous.has_value());
    if (a.imu_from_previous) {
      const PreintegratedImu &ia = *a.imu_from_previous, &ib = *b.imu_from_previous;
      EXPECT_NEAR(ib.dt(), ia.dt(), 1e-12);
      EXPECT_LT((ib.delta_R() - ia.delta_R()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((ib.delta_v() - ia.delta_v()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((ib.delta_p() - ia.delta_p()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((ib.dR_dbg() - ia.dR_dbg()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((ib.dv_dba() - ia.dv_dba()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((ib.dp_dbg() - ia.dp_dbg()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((ib.covariance() - ia.covariance()).cwiseAbs().maxCoeff(), 1e-18);
      EXPECT_EQ(ib.t_start_ns(), ia.t_start_ns());
      EXPECT_EQ(ib.t_end_ns(), ia.t_end_ns());
      EXPECT_TRUE(ib.linearization_bias().b_g == ia.linearization_bias().b_g);
      EXPECT_EQ(ib.noise().accelerometer_random_walk, ia.noise().accelerometer_random_walk);
      ASSERT_EQ(ib.steps().size(), ia.steps().size());
      for (std::size_t s = 0; s < ia.steps().size(); ++s) {
        EXPECT_EQ(ib.steps()[s].dt, ia.steps()[s].dt);
        EXPECT_TRUE(ib.steps()[s].gyro == ia.steps()[s].gyro && ib.steps()[s].accel == ia.steps()[s].accel);
      }
    }
    expect_same_global(a.unified_descriptor, b.unified_descriptor);
    EXPECT_EQ(loaded.covisible_keyframes(id), saved.covisible_keyframes(id));
  }
  for (MapPointId pid : saved.point_ids()) {
    SCOPED_TRACE("point " + std::to_string(pid));
    const MapPoint& a = *saved.point(pid);
    const MapPoint& b = *loaded.point(pid);
    EXPECT_TRUE(b.P_w == a.P_w);
    EXPECT_EQ(b.observations, a.observations);
    EXPECT_TRUE(same_mat(a.descriptor, b.descriptor));
    EXPECT_TRUE(b.descriptor.empty() || (b.descriptor.rows == 1 && b.descriptor.isContinuous()));
    EXPECT_TRUE(b.normal_w == a.normal_w);
    EXPECT_EQ(b.min_distance, a.min_distance);
    EXPECT_EQ(b.max_distance, a.max_distance);
    EXPECT_EQ(b.first_keyframe, a.first_keyframe);
    EXPECT_EQ(b.visible, a.visible);
    EXPECT_EQ(b.found, a.found);
    EXPECT_FALSE(b.bad);
  }
}

class MapIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    rig_ = make_rig();
    map_ = make_map(rig_, 14, 40, 7);
    path_ = temp_path(std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".gfmap");
    save_map(path_, *map_, rig_);
  }
  void TearDown() override { std::remove(path_.c_str()); }

  Rig rig_;
  std::unique_ptr<Map> map_;
  std::string path_;
};

// ---------------------------------------------------------------- round trips

TEST_F(MapIoTest, TestMapIsNonTrivial) {
  // The scenario really has what the round trip is meant to cover.
  EXPECT_EQ(map_->num_keyframes(), 12u);
  EXPECT_LT(map_->num_points(), map_->all_points().size());
  int with_range = 0, without_range = 0;
  for (KeyFrameId id : map_->keyframe_ids()) {
    const KeyFrame& kf = *map_->keyframe(id);
    if (kf.imu_from_previous) (kf.imu_from_previous->t_start_ns() ? with_range : without_range)++;
  }
  EXPECT_GE(with_range, 9);
  EXPECT_EQ(without_range, 1);
  EXPECT_GT(map_->covisible_keyframes(map_->keyframe_ids()[3]).size(), 1u);
  // Poses whose quaternion SE3 would change by normalising it again (the file must not).
  int not_fixed = 0;
  for (KeyFrameId id : map_->keyframe_ids()) {
    const Eigen::Quaterniond& q = map_->keyframe(id)->T_w_b.quaternion();
    not_fixed += SE3(q, Eigen::Vector3d::Zero()).quaternion().coeffs() != q.coeffs() ? 1 : 0;
  }
  EXPECT_GE(not_fixed, 1);
}

TEST_F(MapIoTest, LoadGivesTheSavedMap) {
  const std::unique_ptr<Map> loaded = load_map(path_, rig_);
  ASSERT_NE(loaded->rig(), nullptr);
  EXPECT_EQ(loaded->rig()->size(), 3u);
  expect_same_map(*map_, *loaded);
  expect_consistent(*loaded);
  // Point descriptors are independent rows: writing one leaves its neighbours alone.
  const std::vector<MapPointId> ids = loaded->point_ids();
  cv::Mat first = loaded->point(ids[0])->descriptor;
  first.setTo(cv::Scalar(0));
  EXPECT_TRUE(same_mat(loaded->point(ids[1])->descriptor, map_->point(ids[1])->descriptor));
}

TEST_F(MapIoTest, SaveLoadSaveGivesIdenticalBytes) {
  const std::unique_ptr<Map> loaded = load_map(path_, rig_);
  const std::string again = temp_path("again.gfmap");
  save_map(again, *loaded, rig_);
  const std::vector<uint8_t> a = read_bytes(path_), b = read_bytes(again);
  EXPECT_GT(a.size(), 100000u);
  EXPECT_TRUE(a == b) << a.size() << " vs " << b.size() << " bytes";
  std::remove(again.c_str());
}

// The inertial flag is saved as it is: the test map's keyframes have velocities, which the
// tracker fills before any IMU initialisation, so they do not make a map inertial. Files of
// versions 1 and 2 (no flag) load inertial when a keyframe has a velocity, as they always did.
TEST_F(MapIoTest, TheInertialFlagIsSavedAndOlderVersionsGuessItFromVelocities) {
  int with_velocity = 0;
  for (KeyFrameId id : map_->keyframe_ids()) with_velocity += map_->keyframe(id)->v_w.squaredNorm() > 0.0 ? 1 : 0;
  ASSERT_GT(with_velocity, 0);
  ASSERT_FALSE(map_->inertial());
  EXPECT_FALSE(load_map(path_, rig_)->inertial());
  map_->set_inertial(true);
  const std::string inertial = temp_path("inertial.gfmap");
  save_map(inertial, *map_, rig_);
  EXPECT_TRUE(load_map(inertial, rig_)->inertial());
  const std::vector<uint8_t> flag_byte = read_bytes(inertial);
  EXPECT_EQ(flag_byte.size(), read_bytes(path_).size());

  const std::string v2 = temp_path("v2.gfmap");
  write_bytes(v2, test::as_older_version(read_bytes(path_), 2));
  EXPECT_TRUE(load_map(v2, rig_)->inertial());
  for (KeyFrameId id : map_->keyframe_ids()) map_->keyframe(id)->v_w.setZero();
  save_map(inertial, *map_, rig_);
  write_bytes(v2, test::as_older_version(read_bytes(inertial), 2));
  EXPECT_FALSE(load_map(v2, rig_)->inertial());

  // A flag other than 0 or 1 is refused, naming the section.
  std::vector<uint8_t> b = read_bytes(path_);
  const SectionSpan meta = sections_of(b).front();
  b[meta.payload + 16] = 2;
  reseal(b, meta);
  write_bytes(v2, b);
  EXPECT_NE(load_error(v2, rig_).find("inertial flag is 2"), std::string::npos) << load_error(v2, rig_);
  std::remove(inertial.c_str());
  std::remove(v2.c_str());
}

TEST_F(MapIoTest, LoadedMapKeepsMappingWithFreshIds) {
  const std::unique_ptr<Map> loaded = load_map(path_, rig_);
  std::mt19937_64 rng(99);
  const KeyFrameId newest = loaded->newest_keyframe();
  auto kf = make_keyframe(loaded->keyframe(newest)->t_ns + 100'000'000, 3, 40, rng);
  const KeyFrameId id = loaded->add_keyframe(std::move(kf));
  EXPECT_EQ(id, map_->next_keyframe_id());
  EXPECT_EQ(loaded->keyframe(id)->previous, newest);
  EXPECT_EQ(loaded->keyframe(newest)->next, id);
  auto p = std::make_unique<MapPoint>();
  p->P_w = Eigen::Vector3d(1, 2, 3);
  const MapPointId pid = loaded->add_point(std::move(p));
  EXPECT_EQ(pid, map_->next_point_id());
  loaded->add_observation(pid, id, 1, 5);
  loaded->add_observation(pid, newest, 2, 7);
  EXPECT_EQ(loaded->point(pid)->observations.size(), 2u);
  // Culling a loaded keyframe merges its restored pre-integration (time ranges must still
  // line up for the merge to keep one).
  const std::vector<KeyFrameId> ids = loaded->keyframe_ids();
  const KeyFrameId victim = ids[4];
  const KeyFrameId after = loaded->keyframe(victim)->next;
  const double dt_before = loaded->keyframe(victim)->imu_from_previous->dt() +
                           loaded->keyframe(after)->imu_from_previous->dt();
  ASSERT_TRUE(loaded->erase_keyframe(victim));
  EXPECT_NEAR(loaded->keyframe(after)->imu_from_previous->dt(), dt_before, 1e-12);
  EXPECT_TRUE(loaded->keyframe(after)->imu_from_previous->t_start_ns().has_value());
  expect_consistent(*loaded);
  // Statistics recomputed on the loaded map agree with the saved ones.
  for (MapPointId q : loaded->point_ids()) {
    if (q == pid) continue;
    const MapPoint before = *loaded->point(q);
    loaded->update_point_statistics(q);
    if (loaded->point(q)->observations == map_->point(q)->observations) {
      EXPECT_TRUE(same_mat(before.descriptor, loaded->point(q)->descriptor));
      EXPECT_LT((before.normal_w - loaded->point(q)->normal_w).norm(), 1e-12);
    }
  }
}

TEST(MapIoRoundTrip, EmptyMap) {
  const Rig rig = make_rig();
  Map map;
  const std::string path = temp_path("empty.gfmap");
  save_map(path, map, rig);
  const std::unique_ptr<Map> loaded = load_map(path, rig);
  EXPECT_EQ(loaded->all_keyframes().size(), 0u);
  EXPECT_EQ(loaded->all_points().size(), 0u);
  EXPECT_EQ(loaded->next_keyframe_id(), 0);
  std::remove(path.c_str());
}

TEST(MapIoRoundTrip, FloatDescriptorsDenseGlobalAndEmptyMatrices) {
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 640, 480, {400, 400, 320, 240}, {}), SE3()});
  Map map;
  auto kf = std::make_unique<KeyFrame>();
  kf->t_ns = -5;  // negative times are valid
  kf->cameras.resize(1);
  FeatureSet& f = kf->cameras[0].features;
  f.kind = DescriptorKind::kFloat;
  f.descriptors = cv::Mat(3, 256, CV_32F);
  cv::randu(f.descriptors, -1.0f, 1.0f);
  f.descriptors.at<float>(1, 7) = std::numeric_limits<float>::quiet_NaN();  // bits survive
  f.keypoints.resize(3);
  f.keypoints[2].angle = -1.0f;
  f.image_width = 640;  // keypoints need an image size (the loader checks them against it)
  f.image_height = 480;
  f.global.dense = Eigen::VectorXf::Random(4096);
  auto kf2 = std::make_unique<KeyFrame>();
  kf2->cameras.resize(1);  // no keypoints, no descriptors at all
  kf2->cameras[0].features.descriptors = cv::Mat(0, 64, CV_32F);
  map.add_keyframe(std::move(kf));
  map.add_keyframe(std::move(kf2));
  auto p = std::make_unique<MapPoint>();
  p->P_w = Eigen::Vector3d(0, 0, 4);
  p->observations.push_back({0, 0, 2});
  map.add_point(std::move(p));  // a point whose observation has a float descriptor
  const std::string path = temp_path("float.gfmap");
  save_map(path, map, rig);
  const std::unique_ptr<Map> loaded = load_map(path, rig);
  expect_same_map(map, *loaded);
  const cv::Mat& empty = loaded->keyframe(1)->cameras[0].features.descriptors;
  EXPECT_EQ(empty.cols, 64);
  EXPECT_EQ(empty.type(), CV_32F);
  const std::string again = temp_path("float2.gfmap");
  save_map(again, *loaded, rig);
  EXPECT_TRUE(read_bytes(path) == read_bytes(again));
  std::remove(path.c_str());
  std::remove(again.c_str());
}

TEST(MapIoRoundTrip, SaveReplacesAnExistingFileAndLeavesNoTemporary) {
  const Rig rig = make_rig();
  const std::unique_ptr<Map> big = make_map(rig, 8, 20, 3);
  Map small;
  const std::string path = temp_path("replace.gfmap");
  save_map(path, *big, rig);
  save_map(path, small, rig);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_EQ(load_map(path, rig)->all_keyframes().size(), 0u);
  std::remove(path.c_str());
}

// ---------------------------------------------------------------- errors

TEST_F(MapIoTest, MissingFile) {
  const std::string missing = temp_path("no_such_map.gfmap");
  EXPECT_NE(load_error(missing, rig_).find("no such map file"), std::string::npos);
}

TEST_F(MapIoTest, NotAMapFile) {
  const std::string text = temp_path("text.gfmap");
  std::ofstream(text) << "%YAML:1.0\ncameras: []\n";
  EXPECT_NE(load_error(text, rig_).find("not a geoflow map file"), std::string::npos);
  write_bytes(text, {});
  EXPECT_FALSE(load_error(text, rig_).empty());
  std::remove(text.c_str());
}

TEST_F(MapIoTest, NewerFormatVersion) {
  std::vector<uint8_t> b = read_bytes(path_);
  put_u32(b, 8, kMapFormatVersion + 3);
  write_bytes(path_, b);
  const std::string message = load_error(path_, rig_);
  EXPECT_NE(message.find("written by a newer geoflow: format version " + std::to_string(kMapFormatVersion + 3) +
                         ", this build reads up to " + std::to_string(kMapFormatVersion)),
            std::string::npos)
      << message;
}

TEST_F(MapIoTest, TruncatedAtAnyByteIsAnInputError) {
  const std::vector<uint8_t> full = read_bytes(path_);
  std::set<std::size_t> cuts;
  for (std::size_t n = 0; n < 200; ++n) cuts.insert(n);                 // header and first sections
  for (std::size_t n = full.size() - 100; n < full.size(); ++n) cuts.insert(n);  // the end
  for (std::size_t n = 0; n < full.size(); n += 997) cuts.insert(n);    // everywhere between
  for (const SectionSpan& s : sections_of(full)) {
    for (std::size_t d = 0; d < 20; ++d) cuts.insert(s.header + d);
  }
  const std::string cut_path = temp_path("cut.gfmap");
  for (std::size_t n : cuts) {
    write_bytes(cut_path, std::vector<uint8_t>(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n)));
    SCOPED_TRACE("truncated to " + std::to_string(n) + " bytes");
    EXPECT_FALSE(load_error(cut_path, rig_).empty());
  }
  // A tiny map with every kind of record, cut at every single byte.
  const Rig tiny_rig = make_rig();
  Map tiny;
  std::mt19937_64 rng(9);
  for (int k = 0; k < 2; ++k) {
    auto kf = make_keyframe(1'000'000'000 + k * 20'000'000, 3, 2, rng);
    for (KeyFrameCamera& cam : kf->cameras) {
      cam.features.global.bow.erase(std::next(cam.features.global.bow.begin(), 2), cam.features.global.bow.end());
      cam.features.global.bow_features.erase(std::next(cam.features.global.bow_features.begin(), 1),
                                             cam.features.global.bow_features.end());
    }
    kf->unified_descriptor.dense.resize(3);
    if (k == 1) {
      PreintegratedImu imu(ImuBias{}, ImuNoise{});
      imu.add_samples(make_imu(1'000'000'000, 1'020'000'000, rng), 1'000'000'000, 1'020'000'000);
      kf->imu_from_previous = std::move(imu);
    }
    tiny.add_keyframe(std::move(kf));
  }
  for (int p = 0; p < 2; ++p) {
    auto point = std::make_unique<MapPoint>();
    point->P_w = Eigen::Vector3d(1.0 + p, 2.0, 3.0);
    point->observations = {{0, p, p}, {1, 2 - p, 1}};
    tiny.add_point(std::move(point));
  }
  const std::string tiny_path = temp_path("tiny.gfmap");
  save_map(tiny_path, tiny, tiny_rig);
  const std::vector<uint8_t> tiny_bytes = read_bytes(tiny_path);
  for (std::size_t n = 0; n < tiny_bytes.size(); ++n) {
    write_bytes(cut_path, std::vector<uint8_t>(tiny_bytes.begin(), tiny_bytes.begin() + static_cast<std::ptrdiff_t>(n)));
    SCOPED_TRACE("tiny map truncated to " + std::to_string(n) + " bytes");
    EXPECT_FALSE(load_error(cut_path, tiny_rig).empty());
  }
  const std::unique_ptr<Map> tiny_loaded = load_map(tiny_path, tiny_rig);
  EXPECT_EQ(tiny_loaded->num_points(), 2u);
  EXPECT_TRUE(tiny_loaded->keyframe(1)->imu_from_previous.has_value());
  std::remove(tiny_path.c_str());
  // Extra bytes at the end are refused too.
  std::vector<uint8_t> longer = full;
  longer.push_back(0);
  write_bytes(cut_path, longer);
  EXPECT_NE(load_error(cut_path, rig_).find("unexpected bytes"), std::string::npos);
  std::remove(cut_path.c_str());
}

TEST_F(MapIoTest, FlippedByteNamesTheSection) {
  const std::vector<uint8_t> full = read_bytes(path_);
  const std::vector<SectionSpan> sections = sections_of(full);
  ASSERT_EQ(sections.size(), 4u);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"META", "metadata"}, {"RIG ", "rig calibration"}, {"KFRM", "keyframes"}, {"MPTS", "map points"}};
  for (std::size_t s = 0; s < sections.size(); ++s) {
    EXPECT_EQ(sections[s].tag, expected[s].first);
    for (std::size_t at : {sections[s].payload, sections[s].payload + sections[s].length / 2,
                           sections[s].payload + sections[s].length - 1}) {
      std::vector<uint8_t> b = full;
      b[at] ^= 0x10;
      write_bytes(path_, b);
      const std::string message = load_error(path_, rig_);
      EXPECT_NE(message.find("checksum mismatch"), std::string::npos) << message;
      EXPECT_NE(message.find(expected[s].second), std::string::npos) << message;
    }
  }
  std::vector<uint8_t> b = full;
  b[20] ^= 0x01;  // inside the rig fingerprint
  write_bytes(path_, b);
  EXPECT_NE(load_error(path_, rig_).find("header's checksum"), std::string::npos);
}

TEST_F(MapIoTest, WrongRigIsRefusedWithTheDifference) {
  const std::string other_intrinsics = load_error(path_, make_rig(460.0));
  EXPECT_NE(other_intrinsics.find("map was built with a different calibration (3 cameras: cam0 pinhole-radtan 752x480"),
            std::string::npos)
      << other_intrinsics;
  EXPECT_NE(other_intrinsics.find("camera 0 (cam0): intrinsics[0] is 458.654 in the map, 460 in the rig"),
            std::string::npos)
      << other_intrinsics;

  Rig two;
  two.add_camera(rig_.camera(0));
  two.add_camera(rig_.camera(1));
  const std::string fewer = load_error(path_, two);
  EXPECT_NE(fewer.find("different calibration (3 cameras"), std::string::npos) << fewer;
  EXPECT_NE(fewer.find("than the given rig (2 cameras"), std::string::npos) << fewer;

  Rig moved;
  for (std::size_t k = 0; k < 3; ++k) {
    RigCamera c = rig_.camera(k);
    if (k == 2) c.T_b_c.translation().x() += 0.001;
    moved.add_camera(c);
  }
  EXPECT_NE(load_error(path_, moved).find("camera 2 (cam2): the translation of T_b_c differs"), std::string::npos);
}

TEST_F(MapIoTest, RenamedCamerasWithTheSameCalibrationLoad) {
  // Names are not calibration: the map loads and takes the given rig.
  Rig renamed;
  for (const RigCamera& c : rig_.cameras()) renamed.add_camera({"left_" + c.name, c.model, c.T_b_c});
  const std::unique_ptr<Map> loaded = load_map(path_, renamed);
  EXPECT_EQ(loaded->rig()->camera(2).name, "left_cam2");
  EXPECT_EQ(loaded->num_keyframes(), map_->num_keyframes());
}

TEST_F(MapIoTest, CorruptCountsWithValidChecksumsNeverAllocateOrCrash) {
  const std::vector<uint8_t> full = read_bytes(path_);
  const std::vector<SectionSpan> sections = sections_of(full);
  const SectionSpan& keyframes = sections[2];
  const SectionSpan& points = sections[3];
  // Overwrite 4 bytes at many places inside the keyframe and point payloads with huge values,
  // reseal the checksum, and expect an InputError every time (counts, sizes, types, ids).
  std::mt19937_64 rng(5);
  const std::string bad = temp_path("bad_content.gfmap");
  int refused = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const SectionSpan& s = trial % 2 == 0 ? keyframes : points;
    std::vector<uint8_t> b = full;
    const std::size_t at = s.payload + static_cast<std::size_t>(rng() % (s.length - 4));
    put_u32(b, at, trial % 3 == 0 ? 0xFFFFFFFFu : static_cast<uint32_t>(rng()));
    reseal(b, s);
    write_bytes(bad, b);
    try {
      load_map(bad, rig_);  // a change inside a float may well load
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), bad);
      ++refused;
    }
  }
  EXPECT_GT(refused, 50);
  // A keypoint count of 2^32 - 1 right at the first keyframe's first camera.
  std::vector<uint8_t> b = full;
  const std::size_t first_camera = keyframes.payload + 8 + 8 + 8 + 7 * 8 + 3 * 8 + 6 * 8 + 8 + 8 + 1 + 4;
  put_u32(b, first_camera, 0xFFFFFFFFu);
  reseal(b, keyframes);
  write_bytes(bad, b);
  EXPECT_NE(load_error(bad, rig_).find("count of keypoints"), std::string::npos);
  std::remove(bad.c_str());
}

TEST_F(MapIoTest, InconsistentLinksAreRefused) {
  // A point listing an observation its keyframe does not name back.
  std::vector<uint8_t> b = read_bytes(path_);
  const std::vector<SectionSpan> sections = sections_of(b);
  const SectionSpan& points = sections[3];
  // First point record: u64 count, i64 id, 3 f64, u32 n_obs, then (i64 kf, i32 cam, i32 kp).
  ASSERT_GT(b[points.payload + 8 + 8 + 24], 0);  // it has observations
  const std::size_t first_keypoint = points.payload + 8 + 8 + 24 + 4 + 8 + 4;
  put_u32(b, first_keypoint, 39 - b[first_keypoint]);
  reseal(b, points);
  write_bytes(path_, b);
  EXPECT_NE(load_error(path_, rig_).find("inconsistent map"), std::string::npos);
}

TEST(MapIoWrite, UnwritablePathIsAnError) {
  const Rig rig = make_rig();
  Map map;
  try {
    save_map("/nonexistent-geoflow-dir/sub/map.gfmap", map, rig);
    FAIL() << "no error";
  } catch (const InputError&) {
    FAIL() << "a write failure is not an input error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-geoflow-dir/sub/map.gfmap"), std::string::npos) << e.what();
  }
  // A directory in the way of the final name: the rename fails, the temporary is removed.
  const std::string dir = temp_path("a_directory.gfmap");
  fs::create_directories(dir + "/inside");
  EXPECT_THROW(save_map(dir, map, rig), Error);
  EXPECT_FALSE(fs::exists(dir + ".tmp"));
  fs::remove_all(dir);
}

TEST(MapIoWrite, NonFinitePosesAreRefusedAndTheOldFileKept) {
  const Rig rig = make_rig();
  const std::unique_ptr<Map> map = make_map(rig, 6, 10, 2);
  const std::string path = temp_path("nan.gfmap");
  save_map(path, *map, rig);
  const std::vector<uint8_t> before = read_bytes(path);
  map->point(map->point_ids().back())->P_w.x() = std::numeric_limits<double>::quiet_NaN();
  try {
    save_map(path, *map, rig);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite position"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  // The failed save left the previous file as it was, and no temporary.
  EXPECT_TRUE(read_bytes(path) == before);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  std::remove(path.c_str());
}

TEST(MapIoWrite, KeyframeCamerasMustMatchTheRig) {
  const Rig rig = make_rig();
  Map map;
  std::mt19937_64 rng(1);
  map.add_keyframe(make_keyframe(0, 2, 5, rng));
  EXPECT_THROW(save_map(temp_path("mismatch.gfmap"), map, rig), Error);
}

// The file writer streams in chunks and patches section headers already written; the result
// must be the bytes an in-memory writer holds, with the same checksums.
TEST(ByteWriter, StreamingInSmallChunksEqualsInMemory) {
  auto fill = [](ByteWriter& out) {
    std::vector<uint32_t> crcs;
    for (int section = 0; section < 5; ++section) {
      const std::size_t start = out.size();
      out.u64(0);
      out.begin_crc();
      for (int i = 0; i < 37 * (section + 1); ++i) {
        out.i64(-i * 1000003LL);
        out.f32(static_cast<float>(i) * 0.25f);
        out.string(std::string(static_cast<std::size_t>(i % 5), 'x'));
      }
      std::vector<uint8_t> block(300, static_cast<uint8_t>(section));
      out.bytes(block.data(), block.size());  // larger than a chunk
      crcs.push_back(out.end_crc());
      out.patch_u64(start, out.size() - start);
      out.patch_u32(start + 8, crcs.back());  // a patch inside the payload, bytes long gone
    }
    return crcs;
  };
  ByteWriter memory;
  const std::vector<uint32_t> memory_crcs = fill(memory);
  const std::string path = temp_path("stream.bin");
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  {
    ByteWriter file(fd, path, 64);
    EXPECT_EQ(fill(file), memory_crcs);
    file.flush();
    EXPECT_EQ(file.size(), memory.size());
  }
  ::close(fd);
  const std::vector<uint8_t> streamed = read_bytes(path);
  EXPECT_TRUE(streamed == std::vector<uint8_t>(memory.data(), memory.data() + memory.size()));
  std::remove(path.c_str());
}

TEST(Crc32, KnownAnswer) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(s.data()), s.size()), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
  // Incremental use gives the same value.
  const uint32_t part = crc32(reinterpret_cast<const uint8_t*>(s.data()), 4);
  EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(s.data()) + 4, 5, part), 0xCBF43926u);
}

TEST(Crc32, MatchesTheBitwiseDefinitionAtAnyLengthAndSplit) {
  // The eight-bytes-at-a-time tables against the definition, one bit at a time.
  auto bitwise = [](const uint8_t* data, std::size_t n) {
    uint32_t crc = 0xFFFFFFFFu;
    for (std::size_t i = 0; i < n; ++i) {
      crc ^= data[i];
      for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
    }
    return ~crc;
  };
  std::mt19937_64 rng(11);
  std::vector<uint8_t> data(1000);
  for (uint8_t& b : data) b = static_cast<uint8_t>(rng());
  for (std::size_t n : {0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 999, 1000}) {
    EXPECT_EQ(crc32(data.data(), n), bitwise(data.data(), n)) << n;
    const std::size_t split = n / 3;
    EXPECT_EQ(crc32(data.data() + split, n - split, crc32(data.data(), split)), bitwise(data.data(), n)) << n;
  }
}

}  // namespace
}  // namespace geoflow
