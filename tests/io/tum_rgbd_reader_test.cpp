#include "io/tum_rgbd_reader.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>

#include "io/io_test_util.h"
#include "io/trajectory.h"

namespace geoflow {
namespace {

using test::expect_input_error;
using test::TempDir;
using test::write_file;

std::string what(const std::exception& e) { return e.what(); }

std::string seconds_text(int64_t t_ns) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%lld.%06lld", static_cast<long long>(t_ns / 1'000'000'000),
                static_cast<long long>((t_ns % 1'000'000'000) / 1000));
  return buffer;
}

// A TUM RGB-D folder: 6 colour frames at 30 Hz, depth 12 ms later except for frame 2 (missing),
// ground truth at 100 Hz, accelerometer. Image pixels encode the frame index.
struct FakeTum {
  std::filesystem::path dir;
  std::vector<int64_t> rgb_t;
  std::vector<int64_t> depth_t;
  Trajectory ground_truth;
};

FakeTum make_fake_tum(const std::filesystem::path& dir, int width = 640, int height = 480) {
  FakeTum fake;
  fake.dir = dir;
  std::filesystem::create_directories(dir / "rgb");
  std::filesystem::create_directories(dir / "depth");
  std::string rgb_txt = "# color images\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n";
  std::string depth_txt = "# depth maps\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n";
  const int64_t t0 = 1305031102'175304000LL;
  for (int i = 0; i < 6; ++i) {
    const int64_t t = t0 + i * 33'333'000LL;
    fake.rgb_t.push_back(t);
    const std::string name = "rgb/" + seconds_text(t) + ".png";
    cv::Mat color(height, width, CV_8UC3, cv::Scalar(10 * i, 20 * i, 30 * i));  // B, G, R
    cv::imwrite((dir / name).string(), color);
    rgb_txt += seconds_text(t) + " " + name + "\n";
    if (i == 2) continue;
    const int64_t td = t + 12'000'000;
    fake.depth_t.push_back(td);
    const std::string dname = "depth/" + seconds_text(td) + ".png";
    cv::Mat depth(height, width, CV_16UC1, cv::Scalar(1000 * (i + 1)));
    cv::imwrite((dir / dname).string(), depth);
    depth_txt += seconds_text(td) + " " + dname + "\n";
  }
  write_file(dir / "rgb.txt", rgb_txt);
  write_file(dir / "depth.txt", depth_txt);
  for (int i = 0; i < 25; ++i) {
    StampedPose p;
    p.t_ns = t0 - 10'000'000 + i * 10'000'000LL;
    p.T_w_b = SE3(so3_exp(Eigen::Vector3d(0.0, 0.01 * i, 0.0)), Eigen::Vector3d(1.0 + 0.001 * i, 0.5, 1.5));
    fake.ground_truth.push_back(p);
  }
  write_tum_trajectory((dir / "groundtruth.txt").string(), fake.ground_truth);
  write_file(dir / "accelerometer.txt",
             "# accelerometer data\n# timestamp ax ay az\n" + seconds_text(t0) + " 0.1 -9.7 0.2\n" +
                 seconds_text(t0 + 10'000'000) + " 0.2 -9.8 0.3\n");
  return fake;
}

TEST(TumRgbdReader, AssociatesDepthConvertsToMetresAndReadsGroundTruth) {
  TempDir tmp;
  const FakeTum fake = make_fake_tum(tmp.path() / "rgbd_dataset_freiburg1_xyz");
  TumRgbdReader reader(fake.dir.string());
  EXPECT_EQ(reader.format(), "tum");
  EXPECT_EQ(reader.calibration_source(), "TUM fr1");  // guessed from the folder name
  EXPECT_EQ(reader.num_cameras(), 1u);
  EXPECT_EQ(reader.rig().model(0).intrinsics(), (std::vector<double>{517.3, 516.5, 318.6, 255.3}));
  EXPECT_EQ(reader.rig().model(0).distortion().size(), 5u);
  EXPECT_LT(reader.rig().T_b_c(0).log().norm(), 1e-15);
  EXPECT_TRUE(reader.has_depth());
  EXPECT_FALSE(reader.has_imu());
  EXPECT_TRUE(reader.imu_samples().empty());
  ASSERT_EQ(reader.accelerometer().size(), 2u);
  EXPECT_EQ(reader.accelerometer()[1].accel, Eigen::Vector3d(0.2, -9.8, 0.3));
  EXPECT_EQ(reader.accelerometer()[1].t_ns, fake.rgb_t[0] + 10'000'000);

  ASSERT_TRUE(reader.has_ground_truth());
  ASSERT_EQ(reader.ground_truth().size(), fake.ground_truth.size());
  EXPECT_EQ(reader.ground_truth()[3].t_ns, fake.ground_truth[3].t_ns);
  EXPECT_LT((reader.ground_truth()[3].T_w_b.matrix() - fake.ground_truth[3].T_w_b.matrix()).cwiseAbs().maxCoeff(), 1e-9);

  // Frame 2 has no depth within 20 ms: dropped and reported.
  EXPECT_EQ(reader.num_frames(), 5u);
  ASSERT_EQ(reader.sync_report().dropped.size(), 1u);
  EXPECT_EQ(reader.sync_report().dropped[0].t_ns, fake.rgb_t[2]);
  EXPECT_NE(reader.sync_report().dropped[0].file.find(seconds_text(fake.rgb_t[2]) + ".png"), std::string::npos);

  const std::vector<int> kept = {0, 1, 3, 4, 5};
  MultiFrame f;
  for (int i : kept) {
    ASSERT_TRUE(reader.next(&f));
    EXPECT_EQ(f.t_ns, fake.rgb_t[static_cast<std::size_t>(i)]);  // exact ns from the decimal text
    ASSERT_EQ(f.images.size(), 1u);
    ASSERT_EQ(f.images[0].type(), CV_8UC1);  // converted to gray
    const double gray = 0.114 * 10 * i + 0.587 * 20 * i + 0.299 * 30 * i;
    EXPECT_NEAR(f.images[0].at<uint8_t>(100, 100), gray, 1.0);
    ASSERT_EQ(f.depth.size(), 1u);
    ASSERT_EQ(f.depth[0].type(), CV_32FC1);
    EXPECT_FLOAT_EQ(f.depth[0].at<float>(7, 9), static_cast<float>(1000.0 * (i + 1) / 5000.0));
    EXPECT_TRUE(f.imu.empty());
  }
  EXPECT_FALSE(reader.next(&f));
}

TEST(TumRgbdReader, ColourKeptWhenAskedAndWiderToleranceUsesOtherDepth) {
  TempDir tmp;
  const FakeTum fake = make_fake_tum(tmp.path() / "seq");
  DatasetReaderOptions options;
  options.grayscale = false;
  options.tum_intrinsics = "fr3";
  options.depth_tolerance_ns = 30'000'000;
  TumRgbdReader reader(fake.dir.string(), options);
  EXPECT_EQ(reader.rig().model(0).intrinsics(), (std::vector<double>{535.4, 539.2, 320.1, 247.6}));
  EXPECT_TRUE(reader.rig().model(0).distortion().empty());
  // Depth of frame 1 (t1 + 12 ms) is 21.3 ms before frame 2, but already frame 1's: still dropped.
  EXPECT_EQ(reader.num_frames(), 5u);
  MultiFrame f;
  ASSERT_TRUE(reader.next(&f));
  EXPECT_EQ(f.images[0].type(), CV_8UC3);
}

TEST(TumRgbdReader, CamchainBesideTheFilesWins) {
  TempDir tmp;
  const FakeTum fake = make_fake_tum(tmp.path() / "rgbd_dataset_freiburg2_desk");
  Rig rig;
  RigCamera camera;
  camera.name = "cam0";
  camera.model = make_camera_model("pinhole-radtan", 640, 480, {500.0, 501.0, 320.0, 240.0}, {0.1, -0.2, 0.0, 0.0});
  camera.T_b_c = SE3(so3_exp(Eigen::Vector3d(0.0, 0.0, 0.1)), Eigen::Vector3d(0.0, 0.02, 0.0));
  rig.add_camera(camera);
  write_kalibr_camchain((fake.dir / "camchain.yaml").string(), rig);
  TumRgbdReader reader(fake.dir.string());
  EXPECT_EQ(reader.calibration_source(), (fake.dir / "camchain.yaml").string());
  EXPECT_EQ(reader.rig().model(0).intrinsics(), (std::vector<double>{500.0, 501.0, 320.0, 240.0}));
  EXPECT_LT((reader.rig().T_b_c(0).matrix() - camera.T_b_c.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TumRgbdReader, DefaultIntrinsicsByName) {
  EXPECT_EQ(tum_default_camera("fr2").model->intrinsics(), (std::vector<double>{520.9, 521.0, 325.1, 249.7}));
  EXPECT_EQ(tum_default_camera("fr2").model->distortion(), (std::vector<double>{0.2312, -0.7849, -0.0033, -0.0001, 0.9172}));
  EXPECT_EQ(tum_default_camera("ros").model->intrinsics(), (std::vector<double>{525.0, 525.0, 319.5, 239.5}));
  EXPECT_EQ(tum_default_camera("freiburg1").model->width(), 640);
  const InputError e = expect_input_error([] { tum_default_camera("fr4", "config.yaml"); });
  EXPECT_EQ(e.file(), "config.yaml");
  EXPECT_NE(what(e).find("unknown TUM intrinsics 'fr4'"), std::string::npos);
}

TEST(TumRgbdReader, RgbOnlyFolder) {
  TempDir tmp;
  const FakeTum fake = make_fake_tum(tmp.path() / "fr3_office");
  std::filesystem::remove(fake.dir / "depth.txt");
  std::filesystem::remove(fake.dir / "groundtruth.txt");
  TumRgbdReader reader(fake.dir.string());
  EXPECT_EQ(reader.calibration_source(), "TUM fr3");
  EXPECT_FALSE(reader.has_depth());
  EXPECT_FALSE(reader.has_ground_truth());
  EXPECT_EQ(reader.num_frames(), 6u);
  MultiFrame f;
  ASSERT_TRUE(reader.next(&f));
  EXPECT_TRUE(f.depth.empty());
}

TEST(TumRgbdReaderErrors, NoCalibration) {
  TempDir tmp;
  const FakeTum fake = make_fake_tum(tmp.path() / "my_recording");
  const InputError e = expect_input_error([&] { TumRgbdReader r(fake.dir.string()); });
  EXPECT_EQ(e.file(), (fake.dir / "camchain.yaml").string());
  EXPECT_NE(what(e).find("tum_intrinsics"), std::string::npos) << what(e);
}

TEST(TumRgbdReaderErrors, BadListLines) {
  TempDir tmp;
  const FakeTum fake = make_fake_tum(tmp.path() / "fr1_x");
  const std::string rgb = (fake.dir / "rgb.txt").string();
  std::string text = test::read_file(rgb);
  write_file(rgb, text + "1305031102.9 rgb/x.png extra\n");
  InputError e = expect_input_error([&] { TumRgbdReader r(fake.dir.string()); });
  EXPECT_EQ(e.file(), rgb);
  EXPECT_EQ(e.line(), 10);
  EXPECT_NE(what(e).find("expected 'timestamp filename'"), std::string::npos) << what(e);
  write_file(rgb, text + "1305031102.1 rgb/early.png\n");
  e = expect_input_error([&] { TumRgbdReader r(fake.dir.string()); });
  EXPECT_EQ(e.line(), 10);
  EXPECT_NE(what(e).find("out of order"), std::string::npos) << what(e);
  write_file(rgb, text);
  const std::string accel = (fake.dir / "accelerometer.txt").string();
  write_file(accel, "1305031102.175304 0.1 nan 0.2\n");
  e = expect_input_error([&] { TumRgbdReader r(fake.dir.string()); });
  EXPECT_EQ(e.file(), accel);
  EXPECT_EQ(e.line(), 1);
}

TEST(TumRgbdReaderErrors, WrongDepthImage) {
  TempDir tmp;
  const FakeTum fake = make_fake_tum(tmp.path() / "fr1_x");
  const std::string depth0 = (fake.dir / ("depth/" + seconds_text(fake.depth_t[0]) + ".png")).string();
  cv::imwrite(depth0, cv::Mat(480, 640, CV_8UC1, cv::Scalar(3)));
  TumRgbdReader reader(fake.dir.string());
  MultiFrame f;
  const InputError e = expect_input_error([&] { reader.next(&f); });
  EXPECT_EQ(e.file(), depth0);
  EXPECT_NE(what(e).find("16-bit"), std::string::npos) << what(e);
}

TEST(TumRgbdReaderErrors, NotATumFolder) {
  TempDir tmp;
  const InputError e = expect_input_error([&] { TumRgbdReader r(tmp.path().string()); });
  EXPECT_EQ(e.file(), (tmp.path() / "rgb.txt").string());
}

}  // namespace
}  // namespace geoflow
