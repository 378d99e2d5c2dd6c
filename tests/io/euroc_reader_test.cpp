#include "io/euroc_reader.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "io/io_test_util.h"
#include "io/trajectory.h"

namespace geoflow {
namespace {

using test::expect_input_error;
using test::FakeEuroc;
using test::FakeEurocSpec;
using test::TempDir;
using test::write_file;

std::string what(const std::exception& e) { return e.what(); }

void expect_same_rig(const Rig& a, const Rig& b, double tol) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    SCOPED_TRACE("camera " + std::to_string(k));
    EXPECT_EQ(a.model(k).type_name(), b.model(k).type_name());
    EXPECT_EQ(a.model(k).width(), b.model(k).width());
    const auto ia = a.model(k).intrinsics(), ib = b.model(k).intrinsics();
    for (std::size_t i = 0; i < ia.size(); ++i) EXPECT_NEAR(ia[i], ib[i], tol);
    const auto da = a.model(k).distortion(), db = b.model(k).distortion();
    ASSERT_EQ(da.size(), db.size());
    for (std::size_t i = 0; i < da.size(); ++i) EXPECT_NEAR(da[i], db[i], tol);
    EXPECT_LT((a.T_b_c(k).matrix() - b.T_b_c(k).matrix()).cwiseAbs().maxCoeff(), tol);
  }
}

// Reads every frame and checks the IMU partition: each frame gets exactly the samples in
// (previous frame, this frame], and together they are every sample up to the last frame.
std::vector<MultiFrame> read_all_and_check_imu(DatasetReader& reader) {
  std::vector<MultiFrame> frames;
  MultiFrame f;
  while (reader.next(&f)) frames.push_back(f);
  EXPECT_EQ(frames.size(), reader.num_frames());
  EXPECT_FALSE(reader.next(&f));
  ImuSamples delivered;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].index, i);
    for (const ImuSample& s : frames[i].imu) {
      EXPECT_LE(s.t_ns, frames[i].t_ns);
      if (i > 0) {
        EXPECT_GT(s.t_ns, frames[i - 1].t_ns);
      }
      delivered.push_back(s);
    }
  }
  return frames;
}

void expect_imu_covers_all_up_to(const std::vector<MultiFrame>& frames, const ImuSamples& all,
                                 int64_t from_exclusive) {
  ImuSamples delivered;
  for (const MultiFrame& f : frames) delivered.insert(delivered.end(), f.imu.begin(), f.imu.end());
  ImuSamples expected;
  for (const ImuSample& s : all) {
    if (s.t_ns > from_exclusive && s.t_ns <= frames.back().t_ns) expected.push_back(s);
  }
  ASSERT_EQ(delivered.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(delivered[i].t_ns, expected[i].t_ns);
    EXPECT_EQ(delivered[i].gyro, expected[i].gyro);
    EXPECT_EQ(delivered[i].accel, expected[i].accel);
  }
}

class EurocReaderCameras : public ::testing::TestWithParam<int> {};

TEST_P(EurocReaderCameras, ReadsCountsTimestampsImagesImuAndCalibration) {
  const int n = GetParam();
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = n;
  spec.mix_models = true;
  spec.camera_offset_ns = {0, 300'000, -500'000, 1'000'000, -900'000};  // spread 1.9 ms < 2 ms
  const FakeEuroc fake = test::make_fake_euroc(dir.path(), spec);

  EurocReader reader(dir.path().string());
  EXPECT_EQ(reader.format(), "euroc");
  EXPECT_EQ(reader.num_cameras(), static_cast<std::size_t>(n));
  EXPECT_EQ(reader.num_frames(), static_cast<std::size_t>(spec.num_frames));
  EXPECT_TRUE(reader.has_imu());
  EXPECT_FALSE(reader.has_depth());
  EXPECT_FALSE(reader.has_ground_truth());
  EXPECT_TRUE(reader.sync_report().dropped.empty());
  EXPECT_EQ(reader.sync_report().synchronized_frames, static_cast<std::size_t>(spec.num_frames));
  expect_same_rig(reader.rig(), fake.rig, 1e-12);
  for (int k = 0; k < n; ++k) EXPECT_EQ(reader.rig().camera(static_cast<std::size_t>(k)).name, "cam" + std::to_string(k));
  ASSERT_TRUE(reader.imu_noise().has_value());
  EXPECT_EQ(reader.imu_noise()->gyroscope_noise_density, fake.noise.gyroscope_noise_density);
  EXPECT_EQ(reader.imu_noise()->accelerometer_random_walk, fake.noise.accelerometer_random_walk);
  EXPECT_EQ(reader.camera_rates_hz(), std::vector<double>(static_cast<std::size_t>(n), 20.0));

  const std::vector<MultiFrame> frames = read_all_and_check_imu(reader);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(spec.num_frames));
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].t_ns, fake.camera_t[0][i]);
    ASSERT_EQ(frames[i].images.size(), static_cast<std::size_t>(n));
    EXPECT_TRUE(frames[i].depth.empty());
    for (int k = 0; k < n; ++k) {
      const cv::Mat& image = frames[i].images[static_cast<std::size_t>(k)];
      EXPECT_EQ(frames[i].camera_t_ns[static_cast<std::size_t>(k)], fake.camera_t[static_cast<std::size_t>(k)][i]);
      ASSERT_EQ(image.type(), CV_8UC1);
      EXPECT_EQ(image.cols, spec.width);
      EXPECT_EQ(image.rows, spec.height);
      EXPECT_EQ(image.at<uint8_t>(3, 5), test::pixel_code(k, static_cast<int>(i)));
    }
  }
  // The first frame also gets the samples before it: nothing up to the last frame is lost.
  expect_imu_covers_all_up_to(frames, fake.imu, INT64_MIN);
  EXPECT_FALSE(frames[0].imu.empty());
  EXPECT_LT(frames[0].imu.front().t_ns, frames[0].t_ns);
  // 50 ms frames, 5 ms IMU: 10 samples per later frame.
  EXPECT_EQ(frames[3].imu.size(), 10u);
  EXPECT_EQ(frames[3].imu.back().t_ns <= frames[3].t_ns, true);

  reader.rewind();
  MultiFrame again;
  ASSERT_TRUE(reader.next(&again));
  EXPECT_EQ(again.t_ns, frames[0].t_ns);
  EXPECT_EQ(again.imu.size(), frames[0].imu.size());
}

INSTANTIATE_TEST_SUITE_P(OneTwoFive, EurocReaderCameras, ::testing::Values(1, 2, 5));

TEST(EurocReader, AcceptsTheMav0FolderItselfAndOpenDataset) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 1;
  test::make_fake_euroc(dir.path(), spec);
  EurocReader reader((dir.path() / "mav0").string());
  EXPECT_EQ(reader.num_frames(), static_cast<std::size_t>(spec.num_frames));
  std::unique_ptr<DatasetReader> generic = open_dataset("euroc", dir.path().string());
  EXPECT_EQ(generic->num_cameras(), 1u);
  const InputError e = expect_input_error([&] { open_dataset("kitty", dir.path().string()); });
  EXPECT_NE(what(e).find("unknown dataset format 'kitty'"), std::string::npos);
}

TEST(EurocReader, CamchainOverridesSensorYamlFiles) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 3;
  test::make_fake_euroc(dir.path(), spec);
  RigCalibration calib;
  calib.rig = test::make_test_rig(3, spec.width, spec.height, /*mix=*/false);
  RigCamera changed = calib.rig.camera(2);
  changed.model = make_camera_model("kannala-brandt", spec.width, spec.height, {20.0, 20.5, 16.0, 12.0},
                                    {0.01, 0.002, -0.001, 0.0005});
  calib.rig = Rig({calib.rig.camera(0), calib.rig.camera(1), changed});
  calib.timeshift_cam_imu_ns = {0, 1000, -2000};
  write_kalibr_camchain((dir.path() / "camchain.yaml").string(), calib);
  EurocReader reader(dir.path().string());
  expect_same_rig(reader.rig(), calib.rig, 1e-12);
  EXPECT_EQ(reader.calibration().timeshift_cam_imu_ns, calib.timeshift_cam_imu_ns);

  // A camchain with a different number of cameras than folders is an error naming it.
  write_kalibr_camchain((dir.path() / "camchain.yaml").string(), test::make_test_rig(2, spec.width, spec.height, false));
  const InputError e = expect_input_error([&] { EurocReader r(dir.path().string()); });
  EXPECT_EQ(e.file(), (dir.path() / "camchain.yaml").string());
  EXPECT_NE(what(e).find("has 2 cameras"), std::string::npos) << what(e);
}

TEST(EurocReader, ImuSensorExtrinsicsDefineTheBodyFrame) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 1;
  const FakeEuroc fake = test::make_fake_euroc(dir.path(), spec);
  // Move the IMU in EuRoC's body frame B: T_B_imu = [Rx(90) | (0.1, 0.2, 0.3)].
  write_file(dir.path() / "mav0/imu0/sensor.yaml",
             "%YAML:1.0\nsensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n"
             "  data: [1.0, 0.0, 0.0, 0.1,  0.0, 0.0, -1.0, 0.2,  0.0, 1.0, 0.0, 0.3,  0.0, 0.0, 0.0, 1.0]\n"
             "rate_hz: 200\ngyroscope_noise_density: 1.0e-4\ngyroscope_random_walk: 1.0e-5\n"
             "accelerometer_noise_density: 1.0e-3\naccelerometer_random_walk: 1.0e-4\n");
  EurocReader reader(dir.path().string());
  Eigen::Matrix3d Rx;
  Rx << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const SE3 T_B_imu(Rx, Eigen::Vector3d(0.1, 0.2, 0.3));
  const SE3 expected = T_B_imu.inverse() * fake.rig.T_b_c(0);
  EXPECT_LT((reader.rig().T_b_c(0).matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(EurocReader, DepthImagesAndGroundTruth) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 2;
  const FakeEuroc fake = test::make_fake_euroc(dir.path(), spec);
  // depth1 only, missing at frame 4.
  const auto depth_dir = dir.path() / "mav0/depth1";
  std::filesystem::create_directories(depth_dir / "data");
  std::vector<EurocImageEntry> entries;
  for (int i = 0; i < spec.num_frames; ++i) {
    if (i == 4) continue;
    const int64_t t = fake.camera_t[1][static_cast<std::size_t>(i)];
    cv::Mat depth(spec.height, spec.width, CV_16UC1, cv::Scalar(5000 + 500 * i));
    depth.at<uint16_t>(0, 0) = 0;  // no measurement
    const std::string name = std::to_string(t) + ".png";
    cv::imwrite((depth_dir / "data" / name).string(), depth);
    entries.push_back({t, name, 0});
  }
  write_euroc_image_csv((depth_dir / "data.csv").string(), entries);
  std::vector<GroundTruthState> gt;
  for (int i = 0; i < 30; ++i) {
    GroundTruthState s;
    s.t_ns = spec.t0_ns + i * 12'345'678;
    s.T_w_b = SE3(so3_exp(Eigen::Vector3d(0.01 * i, 0.0, 0.02)), Eigen::Vector3d(0.1 * i, 1.0, -0.5));
    s.v_w = Eigen::Vector3d(0.1, 0.0, 0.0);
    s.b_g = Eigen::Vector3d(1e-3, 2e-3, 3e-3);
    s.b_a = Eigen::Vector3d(-0.01, 0.02, 0.03);
    gt.push_back(s);
  }
  std::filesystem::create_directories(dir.path() / "mav0/state_groundtruth_estimate0");
  write_euroc_groundtruth((dir.path() / "mav0/state_groundtruth_estimate0/data.csv").string(), gt);

  EurocReader reader(dir.path().string());
  EXPECT_TRUE(reader.has_depth());
  ASSERT_TRUE(reader.has_ground_truth());
  ASSERT_EQ(reader.ground_truth().size(), gt.size());
  ASSERT_EQ(reader.ground_truth_states().size(), gt.size());
  EXPECT_EQ(reader.ground_truth()[7].t_ns, gt[7].t_ns);
  EXPECT_LT((reader.ground_truth()[7].T_w_b.matrix() - gt[7].T_w_b.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((reader.ground_truth_states()[3].b_a - gt[3].b_a).norm(), 1e-15);
  ASSERT_EQ(reader.sync_report().missing_depth.size(), 1u);
  EXPECT_EQ(reader.sync_report().missing_depth[0].camera, 1u);
  EXPECT_EQ(reader.sync_report().missing_depth[0].t_ns, fake.camera_t[1][4]);

  MultiFrame f;
  for (int i = 0; i < spec.num_frames; ++i) {
    ASSERT_TRUE(reader.next(&f));
    ASSERT_EQ(f.depth.size(), 2u);
    EXPECT_TRUE(f.depth[0].empty());  // cam0 has no depth folder
    if (i == 4) {
      EXPECT_TRUE(f.depth[1].empty());
      continue;
    }
    ASSERT_EQ(f.depth[1].type(), CV_32FC1);
    EXPECT_FLOAT_EQ(f.depth[1].at<float>(5, 5), static_cast<float>((5000 + 500 * i) / 5000.0));
    EXPECT_EQ(f.depth[1].at<float>(0, 0), 0.0f);
  }
}

TEST(EurocReader, TimeRangeKeepsTheImuPartition) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 2;
  spec.num_frames = 10;
  const FakeEuroc fake = test::make_fake_euroc(dir.path(), spec);
  DatasetReaderOptions options;
  options.start_offset_ns = 120'000'000;  // frames 3.. (t0 + 150 ms is the first >= 120 ms)
  options.end_offset_ns = 300'000'000;    // .. frame 6 (t0 + 300 ms)
  EurocReader reader(dir.path().string(), options);
  ASSERT_EQ(reader.num_frames(), 4u);
  const std::vector<MultiFrame> frames = read_all_and_check_imu(reader);
  EXPECT_EQ(frames.front().t_ns, fake.camera_t[0][3]);
  EXPECT_EQ(frames.back().t_ns, fake.camera_t[0][6]);
  // The first delivered frame gets the samples since the (skipped) frame before it.
  expect_imu_covers_all_up_to(frames, fake.imu, fake.camera_t[0][2]);
  EXPECT_EQ(frames.front().imu.size(), 10u);
}

TEST(EurocReader, MismatchedCameraTimestampsAreReportedNotPaired) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 2;
  const FakeEuroc fake = test::make_fake_euroc(dir.path(), spec);
  // Shift cam1's frame 3 by 5 ms (tolerance 2 ms).
  std::vector<EurocImageEntry> entries = read_euroc_image_csv((dir.path() / "mav0/cam1/data.csv").string());
  const int64_t shifted = entries[3].t_ns + 5'000'000;
  const std::string new_name = std::to_string(shifted) + ".png";
  std::filesystem::rename(dir.path() / "mav0/cam1/data" / entries[3].filename, dir.path() / "mav0/cam1/data" / new_name);
  entries[3] = {shifted, new_name, 0};
  write_euroc_image_csv((dir.path() / "mav0/cam1/data.csv").string(), entries);

  EurocReader reader(dir.path().string());
  const SyncReport& report = reader.sync_report();
  EXPECT_EQ(reader.num_frames(), static_cast<std::size_t>(spec.num_frames - 1));
  ASSERT_EQ(report.dropped.size(), 2u);
  EXPECT_EQ(report.dropped[0].camera, 0u);
  EXPECT_EQ(report.dropped[0].t_ns, fake.camera_t[0][3]);
  EXPECT_NE(report.dropped[0].file.find(std::to_string(fake.camera_t[0][3]) + ".png"), std::string::npos);
  EXPECT_NE(report.dropped[0].reason.find("5.000 ms away"), std::string::npos) << report.dropped[0].reason;
  EXPECT_EQ(report.dropped[1].camera, 1u);
  EXPECT_EQ(report.dropped[1].t_ns, shifted);
  EXPECT_NE(report.summary().find("2 camera frames dropped"), std::string::npos) << report.summary();

  const std::vector<MultiFrame> frames = read_all_and_check_imu(reader);
  for (const MultiFrame& f : frames) {
    EXPECT_NE(f.t_ns, fake.camera_t[0][3]);
    EXPECT_LE(std::abs(f.camera_t_ns[1] - f.camera_t_ns[0]), 2'000'000);
    // The images really are the same time step in both cameras.
    EXPECT_EQ(f.images[0].at<uint8_t>(0, 0), test::pixel_code(0, static_cast<int>((f.t_ns - spec.t0_ns) / spec.frame_period_ns)));
    EXPECT_EQ(f.images[1].at<uint8_t>(0, 0), test::pixel_code(1, static_cast<int>((f.t_ns - spec.t0_ns) / spec.frame_period_ns)));
  }
  // The dropped frame's IMU samples go to the next delivered frame: no gap.
  expect_imu_covers_all_up_to(frames, fake.imu, INT64_MIN);
  EXPECT_EQ(frames[3].imu.size(), 20u);
}

TEST(EurocReader, FiveCamerasOneMissingFrameDropsThatTimeStepOnly) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 5;
  const FakeEuroc fake = test::make_fake_euroc(dir.path(), spec);
  std::vector<EurocImageEntry> entries = read_euroc_image_csv((dir.path() / "mav0/cam3/data.csv").string());
  entries.erase(entries.begin() + 4);
  write_euroc_image_csv((dir.path() / "mav0/cam3/data.csv").string(), entries);
  EurocReader reader(dir.path().string());
  EXPECT_EQ(reader.num_frames(), static_cast<std::size_t>(spec.num_frames - 1));
  const SyncReport& report = reader.sync_report();
  ASSERT_EQ(report.dropped.size(), 4u);  // cam0, 1, 2 and 4 at that time
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(report.dropped[i].camera, i < 3 ? i : 4u);
    EXPECT_EQ(report.dropped[i].t_ns, fake.camera_t[0][4]);
    EXPECT_NE(report.dropped[i].reason.find("nearest cam3 frame is 50.000 ms away"), std::string::npos) << report.dropped[i].reason;
  }
  const std::vector<MultiFrame> frames = read_all_and_check_imu(reader);
  for (const MultiFrame& f : frames) {
    for (int k = 0; k < 5; ++k) EXPECT_EQ(f.camera_t_ns[static_cast<std::size_t>(k)], f.t_ns);
  }
  expect_imu_covers_all_up_to(frames, fake.imu, INT64_MIN);
}

TEST(EurocReader, WindowsLineEndingsInCsvFiles) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 1;
  const FakeEuroc fake = test::make_fake_euroc(dir.path(), spec);
  for (const char* rel : {"mav0/cam0/data.csv", "mav0/imu0/data.csv"}) {
    std::string text = test::read_file(dir.path() / rel), crlf;
    for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    write_file(dir.path() / rel, crlf);
  }
  EurocReader reader(dir.path().string());
  EXPECT_EQ(reader.num_frames(), static_cast<std::size_t>(spec.num_frames));
  EXPECT_EQ(reader.imu_samples().size(), fake.imu.size());
  MultiFrame f;
  ASSERT_TRUE(reader.next(&f));
  EXPECT_EQ(f.images[0].at<uint8_t>(0, 0), test::pixel_code(0, 0));
}

// ---- bad input: one test per case, each checking the message names the file ----

class EurocReaderErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    spec_.num_cameras = 2;
    fake_ = test::make_fake_euroc(dir_.path(), spec_);
  }
  InputError construction_error() {
    return expect_input_error([&] { EurocReader reader(dir_.path().string()); });
  }
  InputError reading_error() {
    EurocReader reader(dir_.path().string());
    return expect_input_error([&] {
      MultiFrame f;
      while (reader.next(&f)) {
      }
    });
  }
  std::string mav0(const std::string& rel) const { return (dir_.path() / "mav0" / rel).string(); }
  std::string frame_png(int k, int i) const {
    return mav0("cam" + std::to_string(k) + "/data/" + std::to_string(fake_.camera_t[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)]) + ".png");
  }
  void replace_line(const std::string& file, int line_number, const std::string& text) {
    test::replace_line(file, line_number, text);
  }

  TempDir dir_;
  FakeEurocSpec spec_;
  FakeEuroc fake_;
};

TEST_F(EurocReaderErrors, MissingFolder) {
  const InputError e = expect_input_error([&] { EurocReader r((dir_.path() / "nope").string()); });
  EXPECT_NE(what(e).find("nope"), std::string::npos);
  const InputError layout = expect_input_error([&] { EurocReader r((dir_.path() / "mav0/imu0").string()); });
  EXPECT_NE(what(layout).find("not an EuRoC ASL folder"), std::string::npos) << what(layout);
}

TEST_F(EurocReaderErrors, MalformedCsvLineGivesLineNumber) {
  replace_line(mav0("cam1/data.csv"), 4, "1403715273412143104;1403715273412143104.png");
  InputError e = construction_error();
  EXPECT_EQ(e.file(), mav0("cam1/data.csv"));
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(what(e).find(mav0("cam1/data.csv") + ":4: "), std::string::npos) << what(e);
  replace_line(mav0("cam1/data.csv"), 4, "14037152734x,a.png");
  e = construction_error();
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(what(e).find("expected an integer timestamp"), std::string::npos) << what(e);
}

TEST_F(EurocReaderErrors, MalformedImuLineGivesLineNumber) {
  replace_line(mav0("imu0/data.csv"), 6, "1403715273262142976,0.1,0.2,0.3,1.0,2.0");
  InputError e = construction_error();
  EXPECT_EQ(e.file(), mav0("imu0/data.csv"));
  EXPECT_EQ(e.line(), 6);
  EXPECT_NE(what(e).find("expected 7 fields"), std::string::npos) << what(e);
}

TEST_F(EurocReaderErrors, OutOfOrderAndDuplicateTimestamps) {
  std::vector<EurocImageEntry> entries = read_euroc_image_csv(mav0("cam0/data.csv"));
  std::swap(entries[2], entries[3]);
  write_euroc_image_csv(mav0("cam0/data.csv"), entries);
  InputError e = construction_error();
  EXPECT_EQ(e.file(), mav0("cam0/data.csv"));
  EXPECT_EQ(e.line(), 5);  // header + 3 rows before it
  EXPECT_NE(what(e).find("out of order"), std::string::npos) << what(e);

  fake_ = test::make_fake_euroc(dir_.path(), spec_);
  ImuSamples imu = read_euroc_imu_csv(mav0("imu0/data.csv"));
  imu[10].t_ns = imu[9].t_ns;
  write_euroc_imu_csv(mav0("imu0/data.csv"), imu);
  e = construction_error();
  EXPECT_EQ(e.file(), mav0("imu0/data.csv"));
  EXPECT_EQ(e.line(), 12);
  EXPECT_NE(what(e).find("duplicate timestamp"), std::string::npos) << what(e);
}

TEST_F(EurocReaderErrors, WrongImageSizeNamesFileAndSizes) {
  cv::imwrite(frame_png(1, 2), cv::Mat(spec_.height + 1, spec_.width, CV_8UC1, cv::Scalar(0)));
  const InputError e = reading_error();
  EXPECT_EQ(e.file(), frame_png(1, 2));
  EXPECT_NE(what(e).find("image is 32x25 but the calibration of cam1 says 32x24"), std::string::npos) << what(e);
}

TEST_F(EurocReaderErrors, UnreadableImage) {
  write_file(frame_png(0, 5), "this is not a png");
  const InputError e = reading_error();
  EXPECT_EQ(e.file(), frame_png(0, 5));
  EXPECT_NE(what(e).find("cannot read image"), std::string::npos) << what(e);
}

TEST_F(EurocReaderErrors, MissingImage) {
  std::filesystem::remove(frame_png(1, 0));
  const InputError e = reading_error();
  EXPECT_EQ(e.file(), frame_png(1, 0));
  EXPECT_NE(what(e).find("not found"), std::string::npos) << what(e);
}

TEST_F(EurocReaderErrors, BadSensorYaml) {
  std::filesystem::remove(mav0("cam1/sensor.yaml"));
  InputError e = construction_error();
  EXPECT_EQ(e.file(), mav0("cam1/sensor.yaml"));
  EXPECT_NE(what(e).find("not found"), std::string::npos);
  write_file(mav0("cam1/sensor.yaml"), test::read_file(mav0("cam0/sensor.yaml")) + "intrinsics: [1, 2]\n");
  e = construction_error();
  EXPECT_EQ(e.file(), mav0("cam1/sensor.yaml"));
  EXPECT_NE(what(e).find("key 'intrinsics' is given twice"), std::string::npos) << what(e);
}

TEST(EurocReaderRealData, V101MicroStereo) {
  const std::string root = GEOFLOW_SHARED_DIR "/data/euroc_v101_micro";
  if (!std::filesystem::exists(root + "/mav0/cam0/data.csv")) {
    GTEST_SKIP() << "real EuRoC data not found at " << root;
  }
  EurocReader reader(root);
  ASSERT_EQ(reader.num_cameras(), 2u);
  EXPECT_EQ(reader.num_frames(), 20u);
  EXPECT_TRUE(reader.sync_report().dropped.empty());
  const CameraModel& cam0 = reader.rig().model(0);
  EXPECT_EQ(cam0.width(), 752);
  EXPECT_EQ(cam0.height(), 480);
  EXPECT_EQ(cam0.intrinsics(), (std::vector<double>{458.654, 457.296, 367.215, 248.375}));
  EXPECT_EQ(cam0.distortion(), (std::vector<double>{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05}));
  EXPECT_EQ(reader.rig().model(1).intrinsics()[0], 457.587);
  // The published baseline: cam1 sits ~11 cm from cam0.
  const double baseline = (reader.rig().T_b_c(1).translation() - reader.rig().T_b_c(0).translation()).norm();
  EXPECT_NEAR(baseline, 0.110, 0.002);
  ASSERT_TRUE(reader.imu_noise().has_value());
  EXPECT_EQ(reader.imu_noise()->rate_hz, 200.0);
  const ImuSamples& imu = reader.imu_samples();
  ASSERT_GT(imu.size(), 100u);
  const double rate = (imu.size() - 1) / (static_cast<double>(imu.back().t_ns - imu.front().t_ns) * 1e-9);
  EXPECT_NEAR(rate, 200.0, 2.0);

  const std::vector<MultiFrame> frames = read_all_and_check_imu(reader);
  ASSERT_EQ(frames.size(), 20u);
  EXPECT_EQ(frames[0].t_ns, 1403715273262142976LL);
  EXPECT_EQ(frames[19].t_ns, 1403715274212143104LL);
  for (const MultiFrame& f : frames) {
    ASSERT_EQ(f.images.size(), 2u);
    EXPECT_EQ(f.images[0].type(), CV_8UC1);
    EXPECT_EQ(f.images[1].cols, 752);
    EXPECT_EQ(f.camera_t_ns[0], f.camera_t_ns[1]);
  }
  expect_imu_covers_all_up_to(frames, imu, INT64_MIN);
  // 20 Hz frames, 200 Hz IMU: 10 samples between consecutive frames.
  for (std::size_t i = 1; i < frames.size(); ++i) EXPECT_EQ(frames[i].imu.size(), 10u) << i;
  // A real image has texture.
  cv::Scalar mean, stddev;
  cv::meanStdDev(frames[0].images[0], mean, stddev);
  EXPECT_GT(stddev[0], 10.0);
}

}  // namespace
}  // namespace geoflow
