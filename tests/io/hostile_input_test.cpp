// Issue 13 (hostile input): one case per defect the readers and writers had, each a known
// answer that failed before the fix. The command-line cases are in tests/app/hostile_cli_test.cpp
// and the map loader's in tests/map/hostile_map_test.cpp.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <limits>
#include <string>

#include "common/atomic_file.h"
#include "common/error.h"
#include "io/calibration.h"
#include "io/config.h"
#include "io/euroc_csv.h"
#include "io/euroc_reader.h"
#include "io/text_table.h"
#include "io/imu_checks.h"
#include "io/trajectory.h"
#include "io/tum_rgbd_reader.h"
#include "io_test_util.h"

namespace geoflow {
namespace {

using test::expect_input_error;
using test::FakeEurocSpec;
using test::make_fake_euroc;
using test::read_file;
using test::TempDir;
using test::write_file;
namespace fs = std::filesystem;

std::string what(const std::exception& e) { return e.what(); }

std::string one_camera_camchain(const std::string& intrinsics) {
  return "cam0:\n"
         "  camera_model: pinhole\n"
         "  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]\n"
         "  distortion_model: radtan\n"
         "  intrinsics: [" + intrinsics + "]\n"
         "  resolution: [752, 480]\n";
}

// Defect 1: fx = fy = 1e300 (or 1e-300) ran with exit 0 and a focal of -9223372036854775808 px.
TEST(HostileInput, AbsurdIntrinsicsAreRejectedNamingTheFileAndField) {
  TempDir dir;
  const std::string path = dir.file("camchain.yaml");
  for (const char* focal_text : {"1e300", "1e-300", "10"}) {
    const std::string focal = focal_text;
    write_file(path, one_camera_camchain(focal + ", " + focal + ", 367.2, 248.4"));
    const InputError e = expect_input_error([&] { read_kalibr_rig_calibration(path); });
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(what(e).find("fx = "), std::string::npos) << what(e);
    EXPECT_NE(what(e).find("implausible for a 752x480 image"), std::string::npos) << what(e);
  }
  write_file(path, one_camera_camchain("458.6, 457.3, 800, 248.4"));  // principal point off the image
  EXPECT_NE(what(expect_input_error([&] { read_kalibr_rig_calibration(path); })).find("cx = 800 is outside the image"),
            std::string::npos);
  write_file(path, one_camera_camchain("458.6, 45.7, 367.2, 248.4"));  // pixels 10:1
  EXPECT_NE(what(expect_input_error([&] { read_kalibr_rig_calibration(path); })).find("differ by more than a factor"),
            std::string::npos);
  write_file(path, one_camera_camchain("458.654, 457.296, 367.215, 248.375"));  // EuRoC's: fine
  EXPECT_EQ(read_kalibr_rig_calibration(path).rig.size(), 1u);
}

// Defect 1, the other side: every real calibration in the shared data still loads.
TEST(HostileInput, RealCalibrationsPassThePlausibilityRange) {
  const fs::path data = fs::path(GEOFLOW_SHARED_DIR) / "data";
  if (!fs::exists(data / "euroc_v101_micro")) GTEST_SKIP() << "no shared data at " << data;
  int loaded = 0;
  for (const auto& entry : fs::recursive_directory_iterator(data)) {
    const std::string name = entry.path().filename().string();
    if (name == "camchain.yaml" || name == "camchain-imucam.yaml") {
      EXPECT_NO_THROW(read_kalibr_rig_calibration(entry.path().string())) << entry.path();
      ++loaded;
    } else if (name == "sensor.yaml" && entry.path().parent_path().filename().string().rfind("cam", 0) == 0) {
      EXPECT_NO_THROW(read_euroc_camera_sensor(entry.path().string(), "cam")) << entry.path();
      ++loaded;
    }
  }
  EXPECT_GT(loaded, 0);
}

// Defect 5: a write that fails part-way (here: a non-finite pose) used to leave the file cut
// where the old one was; now the old file stays whole and no temporary file is left.
TEST(HostileInput, FailedTrajectoryWriteKeepsTheOldFile) {
  TempDir dir;
  const std::string path = dir.file("traj.txt");
  Trajectory good = {{1'000'000'000, SE3()}, {2'000'000'000, SE3()}};
  write_tum_trajectory(path, good);
  const std::string before = read_file(path);
  Trajectory bad = good;
  for (int i = 0; i < 1000; ++i) bad.push_back({3'000'000'000 + i, SE3()});
  bad.push_back({5'000'000'000, SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(std::nan(""), 0.0, 0.0))});
  EXPECT_THROW(write_tum_trajectory(path, bad), Error);
  EXPECT_EQ(read_file(path), before);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  // The helper itself: a writer that throws after writing leaves the old bytes.
  EXPECT_THROW(write_file_atomically(path, [](int fd, const std::string& tmp) {
                 write_all(fd, "partial", 7, tmp);
                 throw Error("disk full");
               }),
               Error);
  EXPECT_EQ(read_file(path), before);
  // Into a folder that does not exist: an error naming the path, nothing written.
  EXPECT_THROW(write_file_atomically(dir.file("no/such/folder/x.txt"), std::string("x")), Error);
}

// Defect 3 (the marking): a coasted pose is written after a "# coasted" comment, and the file
// stays a valid TUM trajectory.
TEST(HostileInput, CoastedPosesAreMarkedInTheTrajectory) {
  TempDir dir;
  const std::string path = dir.file("traj.txt");
  Trajectory t = {{1'000'000'000, SE3()}, {1'050'000'000, SE3(), true}, {1'100'000'000, SE3()}};
  write_tum_trajectory(path, t);
  const std::string text = read_file(path);
  EXPECT_NE(text.find("# coasted\n1.050000000 "), std::string::npos) << text;
  EXPECT_EQ(text.find("# coasted\n1.000000000"), std::string::npos) << text;
  EXPECT_EQ(read_tum_trajectory(path).size(), 3u);
}

// Defect 6: gyro 1e9 rad/s on a line passed silently (every line: 0 poses, exit 0).
TEST(HostileInput, ImplausibleImuSamplesAreRejectedWithTheLine) {
  TempDir dir;
  const std::string path = dir.file("data.csv");
  write_file(path,
             "#timestamp [ns],w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z\n"
             "1000000000,0.1,0.2,0.3,0.0,0.0,9.81\n"
             "1005000000,1e9,0.2,0.3,0.0,0.0,9.81\n");
  const InputError e = expect_input_error([&] { read_euroc_imu_csv(path); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(what(e).find("gyro x = 1e+09 rad/s is beyond any real IMU"), std::string::npos) << what(e);
  write_file(path, "1000000000,0.1,0.2,0.3,0.0,0.0,9.81\n1005000000,0.1,0.2,0.3,0.0,-5e4,9.81\n");
  EXPECT_NE(what(expect_input_error([&] { read_euroc_imu_csv(path); })).find("accelerometer y"), std::string::npos);
}

// Defect 6: an empty IMU, a late start, gaps of seconds were silent; an IMU on another clock ran.
TEST(HostileInput, ImuCoverageIsWarnedOrRefused) {
  auto imu_from = [](int64_t t0, int64_t t1, int64_t step) {
    ImuSamples s;
    for (int64_t t = t0; t <= t1; t += step) s.push_back({t, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)});
    return s;
  };
  const int64_t s = 1'000'000'000;
  EXPECT_TRUE(imu_coverage_warnings(imu_from(0, 10 * s, 5'000'000), 0, 10 * s, "imu.csv").empty());
  const std::vector<std::string> empty = imu_coverage_warnings({}, 0, 10 * s, "imu.csv");
  ASSERT_EQ(empty.size(), 1u);
  EXPECT_NE(empty[0].find("no IMU samples: the run is visual-only"), std::string::npos);
  const std::vector<std::string> late = imu_coverage_warnings(imu_from(1'500'000'000, 10 * s, 5'000'000), 0, 10 * s, "imu.csv");
  ASSERT_EQ(late.size(), 1u);
  EXPECT_NE(late[0].find("the IMU starts 1.500 s after the first image"), std::string::npos) << late[0];
  ImuSamples gappy = imu_from(0, 2 * s, 5'000'000);
  for (const ImuSample& x : imu_from(5 * s, 10 * s, 5'000'000)) gappy.push_back(x);
  const std::vector<std::string> gaps = imu_coverage_warnings(gappy, 0, 10 * s, "imu.csv");
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_NE(gaps[0].find("1 gap(s) in the IMU longer than 0.100 s, the largest 3.000 s"), std::string::npos) << gaps[0];
  const InputError other_clock =
      expect_input_error([&] { imu_coverage_warnings(imu_from(100 * s, 110 * s, 5'000'000), 0, 10 * s, "imu.csv"); });
  EXPECT_NE(what(other_clock).find("do not overlap the images"), std::string::npos) << what(other_clock);
}

// Defect 7: 16-bit images were always divided by 256: 12-bit data (0..4095) came out near black.
TEST(HostileInput, TwelveBitImagesAreScaledByTheBitsInUse) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 1;
  spec.num_frames = 2;
  const test::FakeEuroc fake = make_fake_euroc(dir.path(), spec);
  for (int i = 0; i < spec.num_frames; ++i) {
    const fs::path png = dir.path() / "mav0/cam0/data" / (std::to_string(fake.camera_t[0][static_cast<std::size_t>(i)]) + ".png");
    cv::Mat twelve(spec.height, spec.width, CV_16UC1, cv::Scalar(1600));
    twelve.at<uint16_t>(0, 0) = 4095;
    ASSERT_TRUE(cv::imwrite(png.string(), twelve));
  }
  EurocReader reader(dir.path().string());
  MultiFrame frame;
  ASSERT_TRUE(reader.next(&frame));
  ASSERT_EQ(frame.images[0].type(), CV_8UC1);
  EXPECT_EQ(frame.images[0].at<uint8_t>(5, 5), 100);  // 1600 / 16, not 1600 / 256 = 6
  EXPECT_EQ(frame.images[0].at<uint8_t>(0, 0), 255);
  // The config can say it: 16 bits in use gives the old top-8-bits reading.
  DatasetReaderOptions sixteen;
  sixteen.image_bits = 16;
  EurocReader told(dir.path().string(), sixteen);
  ASSERT_TRUE(told.next(&frame));
  EXPECT_EQ(frame.images[0].at<uint8_t>(5, 5), 6);
}

// Defect 8: dataset.start_s >= ~9.3e9 overflowed the nanosecond offset and was ignored.
TEST(HostileInput, StartOffsetBeyondTheNanosecondRangeIsRejected) {
  const InputError e =
      expect_input_error([] { parse_system_config("dataset:\n  start_s: 1e10\n", "cfg.yaml"); });
  EXPECT_NE(what(e).find("cfg.yaml"), std::string::npos) << what(e);
  EXPECT_NE(what(e).find("start_s"), std::string::npos) << what(e);
  const InputError end = expect_input_error([] { parse_system_config("dataset:\n  end_s: 1e19\n", "cfg.yaml"); });
  EXPECT_NE(what(end).find("end_s"), std::string::npos) << what(end);
  EXPECT_EQ(parse_system_config("dataset:\n  start_s: 3600\n", "cfg.yaml").reader_options().start_offset_ns,
            3'600'000'000'000);
}

// Defect 9: a float TIFF named .png gave a message naming no file.
TEST(HostileInput, FloatImageUnderAPngNameIsRefusedNamingTheFile) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 1;
  spec.num_frames = 2;
  const test::FakeEuroc fake = make_fake_euroc(dir.path(), spec);
  const fs::path png = dir.path() / "mav0/cam0/data" / (std::to_string(fake.camera_t[0][0]) + ".png");
  const std::string tiff = dir.file("float.tiff");
  ASSERT_TRUE(cv::imwrite(tiff, cv::Mat(spec.height, spec.width, CV_32FC1, cv::Scalar(0.5))));
  fs::copy_file(tiff, png, fs::copy_options::overwrite_existing);
  EurocReader reader(dir.path().string());
  MultiFrame frame;
  const InputError e = expect_input_error([&] { reader.next(&frame); });
  EXPECT_EQ(e.file(), png.string());
  EXPECT_NE(what(e).find("is a 32-bit float image; expected 8- or 16-bit"), std::string::npos) << what(e);
}

// Defect 9: a garbage accelerometer.txt echoed its raw bytes to the terminal.
TEST(HostileInput, GarbageLinesAreQuotedPrintableAndShort) {
  TempDir dir;
  const std::string path = dir.file("accelerometer.txt");
  std::string garbage = "1305031102.17 \x01\x02\x1b[31m\xff\xfe";
  garbage += std::string(500, 'z');
  write_file(path, garbage + "\n");
  const InputError e = expect_input_error([&] { read_tum_accelerometer(path); });
  const std::string m = what(e);
  EXPECT_EQ(e.line(), 1);
  EXPECT_NE(m.find("\\x01\\x02\\x1b[31m\\xff\\xfe"), std::string::npos) << m;
  for (char c : m) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << m;
  EXPECT_LT(m.size(), 300u) << m;
  EXPECT_EQ(printable_text("caf\xc3\xa9 \x7f"), "caf\xc3\xa9 \\x7f");  // valid UTF-8 is kept
}

// Defect 12: a camchain.yaml that is a folder silently fell back to the sensor.yaml files.
TEST(HostileInput, CamchainThatIsAFolderIsAnError) {
  TempDir dir;
  FakeEurocSpec spec;
  spec.num_cameras = 1;
  spec.num_frames = 2;
  make_fake_euroc(dir.path(), spec);
  fs::create_directories(dir.path() / "camchain.yaml");
  const InputError e = expect_input_error([&] { EurocReader reader(dir.path().string()); });
  EXPECT_EQ(e.file(), (dir.path() / "camchain.yaml").string());
  EXPECT_NE(what(e).find("is a directory"), std::string::npos) << what(e);
}

// Found by fuzz_tum_lists (scripts/fuzz.sh, UBSan): ten digits of seconds past 9223372036 s
// overflowed the nanosecond count (signed overflow, a wrapped timestamp); now out of range.
TEST(HostileInput, SecondsBeyondTheNanosecondRangeAreOutOfRange) {
  TempDir dir;
  const std::string path = dir.file("accelerometer.txt");
  write_file(path, "# accelerometer data\n9300000005.000000 -0.1 -9.7 -0.8\n");
  const InputError e = expect_input_error([&] { read_tum_accelerometer(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.line(), 2);
  EXPECT_NE(what(e).find("out of range"), std::string::npos) << what(e);
  // The largest representable time still parses exactly; one nanosecond more does not.
  EXPECT_EQ(parse_seconds_to_ns("9223372036.854775807", "f", 1, "t"), std::numeric_limits<int64_t>::max());
  EXPECT_EQ(parse_seconds_to_ns("-9223372036.854775807", "f", 1, "t"), -std::numeric_limits<int64_t>::max());
  EXPECT_THROW(parse_seconds_to_ns("9223372036.854775808", "f", 1, "t"), InputError);
  EXPECT_THROW(parse_seconds_to_ns("9999999999", "f", 1, "t"), InputError);
}

}  // namespace
}  // namespace geoflow
