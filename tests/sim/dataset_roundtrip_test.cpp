// A rendered short sequence read back by the io readers gives exactly the timestamps,
// calibration, IMU and ground truth that were simulated, and depth equal to the true depth.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "io/euroc_reader.h"
#include "io/tum_rgbd_reader.h"
#include "sim/dataset_writer.h"
#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"

namespace geoflow {
namespace {
namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("geoflow_sim_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

SequenceOptions tiny(double seconds) {
  SequenceOptions o;
  o.seconds = seconds;
  o.image_scale = 0.25;
  o.texels_per_metre = 80.0;
  o.seed = 5;
  return o;
}

void expect_same_rig(const Rig& a, const Rig& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.model(k).type_name(), b.model(k).type_name());
    EXPECT_EQ(a.model(k).width(), b.model(k).width());
    EXPECT_EQ(a.model(k).height(), b.model(k).height());
    EXPECT_EQ(a.model(k).intrinsics(), b.model(k).intrinsics()) << "cam" << k;
    EXPECT_EQ(a.model(k).distortion(), b.model(k).distortion()) << "cam" << k;
    EXPECT_LT((a.T_b_c(k).matrix() - b.T_b_c(k).matrix()).norm(), 1e-12) << "cam" << k;
  }
}

TEST(FormatNsAsSeconds, NineDecimalsExactly) {
  EXPECT_EQ(format_ns_as_seconds(1403715273262142976), "1403715273.262142976");
  EXPECT_EQ(format_ns_as_seconds(5), "0.000000005");
  EXPECT_EQ(format_ns_as_seconds(-1500000000), "-1.500000000");
}

TEST(DatasetRoundTrip, EurocReaderGetsBackTimestampsCalibrationImuAndGroundTruth) {
  const fs::path dir = temp_dir("euroc");
  const SequenceSpec spec = make_sequence_preset("room-stereo", tiny(0.5));
  const SequenceReport report = render_sequence(spec, dir.string());
  const std::vector<int64_t> times = spec.frame_times_ns();
  ASSERT_EQ(times.size(), 11u);  // 0, 50, ..., 500 ms
  EXPECT_EQ(times.front(), kSimEpochNs);
  EXPECT_EQ(times.back(), kSimEpochNs + 500000000);
  EXPECT_EQ(report.frames, times.size());

  EurocReader reader(dir.string());
  ASSERT_EQ(reader.num_frames(), times.size());
  expect_same_rig(reader.rig(), spec.rig);
  EXPECT_FALSE(reader.has_depth());

  // IMU and ground truth: the same simulation, bit for bit (shortest round-trip decimals).
  const SimulatedImu imu = simulate_imu(*spec.trajectory, spec.imu_noise, spec.imu);
  ASSERT_EQ(reader.imu_samples().size(), imu.samples.size());
  for (std::size_t i = 0; i < imu.samples.size(); ++i) {
    EXPECT_EQ(reader.imu_samples()[i].t_ns, imu.samples[i].t_ns);
    EXPECT_EQ(reader.imu_samples()[i].gyro, imu.samples[i].gyro);
    EXPECT_EQ(reader.imu_samples()[i].accel, imu.samples[i].accel);
  }
  ASSERT_TRUE(reader.imu_noise().has_value());
  EXPECT_DOUBLE_EQ(reader.imu_noise()->gyroscope_noise_density, spec.imu_noise.gyroscope_noise_density);
  EXPECT_DOUBLE_EQ(reader.imu_noise()->accelerometer_random_walk, spec.imu_noise.accelerometer_random_walk);
  const std::vector<GroundTruthState> gt = ground_truth_states(*spec.trajectory, imu);
  const std::vector<GroundTruthState>& read_gt = reader.ground_truth_states();
  ASSERT_EQ(read_gt.size(), gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    EXPECT_EQ(read_gt[i].t_ns, gt[i].t_ns);
    EXPECT_LT((read_gt[i].T_w_b.matrix() - gt[i].T_w_b.matrix()).norm(), 1e-12);
    EXPECT_EQ(read_gt[i].v_w, gt[i].v_w);
    EXPECT_EQ(read_gt[i].b_g, gt[i].b_g);
    EXPECT_EQ(read_gt[i].b_a, gt[i].b_a);
  }
  // The biases are the true, non-zero ones.
  EXPECT_GT(read_gt.front().b_g.norm(), 1e-4);
  EXPECT_GT(read_gt.front().b_a.norm(), 1e-3);
  // groundtruth_body.tum holds the same poses.
  const Trajectory tum = read_tum_trajectory((dir / "groundtruth_body.tum").string());
  ASSERT_EQ(tum.size(), gt.size());
  EXPECT_EQ(tum.back().t_ns, gt.back().t_ns);
  EXPECT_LT((tum.back().T_w_b.matrix() - gt.back().T_w_b.matrix()).norm(), 1e-12);

  // Frames: exact timestamps, images of the calibrated size, the IMU partitioned between them.
  MultiFrame frame;
  std::size_t f = 0, imu_total = 0;
  while (reader.next(&frame)) {
    ASSERT_LT(f, times.size());
    EXPECT_EQ(frame.t_ns, times[f]);
    ASSERT_EQ(frame.images.size(), 2u);
    for (std::size_t k = 0; k < 2; ++k) {
      EXPECT_EQ(frame.images[k].type(), CV_8UC1);
      EXPECT_EQ(frame.images[k].cols, spec.rig.model(k).width());
      EXPECT_EQ(frame.images[k].rows, spec.rig.model(k).height());
      EXPECT_GT(cv::mean(frame.images[k])[0], 20.0);
    }
    for (const ImuSample& s : frame.imu) EXPECT_LE(s.t_ns, frame.t_ns);
    imu_total += frame.imu.size();
    ++f;
  }
  EXPECT_EQ(f, times.size());
  EXPECT_EQ(imu_total, 1 + 100u);  // 200 Hz over 0.5 s, first sample at the first frame

  // The record says what was made.
  std::ifstream rec(dir / "simulation.txt");
  std::string text((std::istreambuf_iterator<char>(rec)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("preset: room-stereo\n"), std::string::npos);
  EXPECT_NE(text.find("complete: true\n"), std::string::npos);
  fs::remove_all(dir);
}

TEST(DatasetRoundTrip, RgbdDepthReadsBackAsTheTrueDepthInBothLayouts) {
  const fs::path dir = temp_dir("rgbd");
  SequenceSpec spec = make_sequence_preset("room-rgbd", tiny(0.3));
  spec.add_depth_noise = false;
  render_sequence(spec, dir.string());
  const std::vector<int64_t> times = spec.frame_times_ns();

  EurocReader euroc(dir.string());
  TumRgbdReader tum(dir.string());
  ASSERT_TRUE(euroc.has_depth());
  ASSERT_TRUE(tum.has_depth());
  ASSERT_EQ(euroc.num_frames(), times.size());
  ASSERT_EQ(tum.num_frames(), times.size());
  expect_same_rig(tum.rig(), spec.rig);
  ASSERT_EQ(tum.ground_truth().size(), euroc.ground_truth().size());
  EXPECT_EQ(tum.accelerometer().size(), euroc.imu_samples().size());
  EXPECT_EQ(tum.accelerometer().back().accel, euroc.imu_samples().back().accel);
  EXPECT_EQ(tum.accelerometer().back().t_ns, euroc.imu_samples().back().t_ns);

  const CameraModel& model = spec.rig.model(0);
  MultiFrame fe, ft;
  std::size_t f = 0;
  int checked = 0;
  while (euroc.next(&fe)) {
    ASSERT_TRUE(tum.next(&ft));
    EXPECT_EQ(fe.t_ns, times[f]);
    EXPECT_EQ(ft.t_ns, times[f]);
    ASSERT_EQ(fe.depth.size(), 1u);
    ASSERT_EQ(ft.depth.size(), 1u);
    EXPECT_EQ(cv::norm(fe.depth[0], ft.depth[0], cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(fe.images[0], ft.images[0], cv::NORM_INF), 0.0);
    // Depth = z of the ray hit through the read calibration at the read ground-truth pose,
    // up to the 1/5000 m quantisation.
    const SE3 T_w_c = spec.trajectory->at(fe.t_ns).T_w_b * euroc.rig().T_b_c(0);
    for (int v = 0; v < model.height(); v += 9) {
      for (int u = 0; u < model.width(); u += 9) {
        Eigen::Vector3d b;
        ASSERT_TRUE(euroc.rig().model(0).unproject(Eigen::Vector2d(u, v), &b));
        RayHit hit;
        ASSERT_TRUE(spec.world.intersect(T_w_c.translation(), T_w_c.rotation() * b, &hit));
        const double z = (T_w_c.inverse() * hit.point_w).z();
        EXPECT_NEAR(fe.depth[0].at<float>(v, u), z, 0.5 / 5000.0 + 1e-5) << u << "," << v;
        ++checked;
      }
    }
    ++f;
  }
  EXPECT_EQ(f, times.size());
  EXPECT_GT(checked, 100);
  // The TUM images are links to (or copies of) the EuRoC ones, not a second encoding.
  EXPECT_TRUE(fs::exists(dir / "rgb" / (std::to_string(times[0]) + ".png")));
  EXPECT_TRUE(fs::exists(dir / "depth.txt"));
  fs::remove_all(dir);
}

TEST(DatasetRoundTrip, RefusesToOverwriteAForeignFolderAndReplacesAnEarlierSimulation) {
  const fs::path dir = temp_dir("refuse");
  fs::create_directories(dir);
  { std::ofstream(dir / "precious.txt") << "keep me"; }
  const SequenceSpec spec = make_sequence_preset("room-mono", tiny(0.1));
  EXPECT_THROW(render_sequence(spec, dir.string()), Error);
  EXPECT_TRUE(fs::exists(dir / "precious.txt"));
  fs::remove_all(dir);
  // An earlier, longer simulation is replaced completely (no stale images are left).
  render_sequence(make_sequence_preset("room-mono", tiny(0.3)), dir.string());
  render_sequence(spec, dir.string());
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(dir / "mav0" / "cam0" / "data")) pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, spec.frame_times_ns().size());
  EXPECT_EQ(EurocReader(dir.string()).num_frames(), spec.frame_times_ns().size());
  fs::remove_all(dir);
}

TEST(DatasetRoundTrip, WritersRejectBadFrames) {
  const fs::path dir = temp_dir("writer");
  const SequenceSpec spec = make_sequence_preset("room-mono", tiny(0.1));
  EurocDatasetWriter writer(dir.string(), spec.rig, 20.0);
  const cv::Mat good(spec.rig.model(0).height(), spec.rig.model(0).width(), CV_8UC1, cv::Scalar(9));
  EXPECT_THROW(writer.add_frame(1, {}), Error);                          // wrong camera count
  EXPECT_THROW(writer.add_frame(1, {cv::Mat(4, 4, CV_8UC1)}), Error);    // wrong size
  writer.add_frame(10, {good});
  EXPECT_THROW(writer.add_frame(10, {good}), Error);                     // not increasing
  EXPECT_THROW(EurocDatasetWriter(dir.string(), spec.rig, 20.0, {3}), Error);  // no such depth camera
  EXPECT_THROW(EurocDatasetWriter(dir.string(), spec.rig, 0.0), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace geoflow
