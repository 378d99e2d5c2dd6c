// KittiOdometryReader and the KITTI text files on a synthetic sequence written here (official
// layout dataset/sequences/NN + dataset/poses/NN.txt), every bad-input case, and the real piece.
#include "io/kitti_odometry_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>

#include "io/kitti_files.h"
#include "io_test_util.h"

namespace geoflow {
namespace {

using test::expect_input_error;
using test::pixel_code;
using test::TempDir;
using test::write_file;
namespace fs = std::filesystem;

constexpr double kFx = 50.5, kFy = 51.25, kCx = 19.5, kCy = 9.75, kBaseline = 0.54;
constexpr int kWidth = 40, kHeight = 20;

std::string p_line(const std::string& key, double tx) {
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%s: %.12e 0 %.12e %.12e 0 %.12e %.12e 0 0 0 1 0\n", key.c_str(), kFx, kCx, tx,
                kFy, kCy);
  return buf;
}

std::string frame_name(int i) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06d.png", i);
  return name;
}

// Ground-truth pose of frame i: driving along z (KITTI's forward axis) while turning about y.
SE3 true_pose(int i) {
  const double yaw = 0.05 * i;
  return SE3(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY())),
             Eigen::Vector3d(0.3 * i * i * 0.01, -0.01 * i, 1.1 * i));
}

std::string pose_row(const SE3& T) {
  const Eigen::Matrix4d M = T.matrix();
  std::string row;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      char buf[40];
      std::snprintf(buf, sizeof(buf), "%s%.9e", row.empty() ? "" : " ", M(r, c));
      row += buf;
    }
  }
  return row + "\n";
}

struct FakeKitti {
  fs::path sequence;  // dataset/sequences/07
  fs::path poses;     // dataset/poses/07.txt
};

// Frame i at time 0.1 i s (written as the devkit does, in exponent notation).
FakeKitti make_fake_kitti(const fs::path& root, int num_frames = 5, bool with_poses = true) {
  FakeKitti fake;
  fake.sequence = root / "dataset" / "sequences" / "07";
  fake.poses = root / "dataset" / "poses" / "07.txt";
  write_file(fake.sequence / "calib.txt", p_line("P0", 0.0) + p_line("P1", -kBaseline * kFx) +
                                              p_line("P2", 44.0) + p_line("P3", -300.0) +
                                              "Tr: 1 0 0 0.1 0 1 0 0.2 0 0 1 0.3\n");
  std::string times, poses;
  for (int i = 0; i < num_frames; ++i) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%e\n", 0.1 * i);
    times += buf;
    poses += pose_row(true_pose(i));
  }
  write_file(fake.sequence / "times.txt", times);
  if (with_poses) write_file(fake.poses, poses);
  for (int k = 0; k < 2; ++k) {
    const fs::path dir = fake.sequence / ("image_" + std::to_string(k));
    fs::create_directories(dir);
    for (int i = 0; i < num_frames; ++i) {
      cv::imwrite((dir / frame_name(i)).string(), cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(pixel_code(k, i))));
    }
  }
  return fake;
}

// The InputError the reader throws on the sequence, with its message checked.
void expect_reader_error(const FakeKitti& fake, const fs::path& file, int line, const std::string& part) {
  const InputError e = expect_input_error([&] { KittiOdometryReader reader(fake.sequence.string()); });
  EXPECT_EQ(fs::path(e.file()).lexically_normal(), file.lexically_normal()) << e.what();
  EXPECT_EQ(e.line(), line) << e.what();
  EXPECT_NE(e.message().find(part), std::string::npos) << e.what();
}

TEST(KittiOdometryReader, RigIsTheRectifiedStereoPairWithBodyAtCam0) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path());
  KittiOdometryReader reader(fake.sequence.string());
  EXPECT_EQ(reader.format(), "kitti");
  EXPECT_FALSE(reader.has_imu());
  EXPECT_FALSE(reader.has_depth());
  ASSERT_EQ(reader.num_cameras(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const CameraModel& model = reader.rig().model(k);
    EXPECT_EQ(model.width(), kWidth);
    EXPECT_EQ(model.height(), kHeight);
    EXPECT_EQ(model.intrinsics(), (std::vector<double>{kFx, kFy, kCx, kCy}));
    EXPECT_TRUE(model.distortion().empty() ||
                std::all_of(model.distortion().begin(), model.distortion().end(), [](double d) { return d == 0.0; }));
    EXPECT_NEAR((reader.rig().T_b_c(k).rotation() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
  }
  EXPECT_EQ(reader.rig().camera(0).name, "cam0");
  EXPECT_EQ(reader.rig().camera(1).name, "cam1");
  EXPECT_NEAR(reader.rig().T_b_c(0).translation().norm(), 0.0, 1e-15);
  // cam1 sits at +b along cam0's x axis: b = -P1[0,3] / fx.
  const Eigen::Vector3d c1 = reader.rig().T_b_c(1).translation();
  EXPECT_NEAR(c1.x(), kBaseline, 1e-12);
  EXPECT_NEAR(c1.y(), 0.0, 1e-15);
  EXPECT_NEAR(c1.z(), 0.0, 1e-15);
  // A point 5 m ahead projects 50.5 * 0.54 / 5 px further left in the right image.
  Eigen::Vector2d uv0, uv1;
  const Eigen::Vector3d P(0.2, 0.1, 5.0);
  ASSERT_TRUE(reader.rig().project(0, SE3::identity(), P, &uv0));
  ASSERT_TRUE(reader.rig().project(1, SE3::identity(), P, &uv1));
  EXPECT_NEAR(uv0.x() - uv1.x(), kFx * kBaseline / 5.0, 1e-9);
  EXPECT_NEAR(uv0.y() - uv1.y(), 0.0, 1e-12);
  // The overlap test that makes the run a stereo pair with one-frame initialisation.
  EXPECT_TRUE(reader.rig().cameras_overlap(0, 1));
  EXPECT_TRUE(reader.rig().cameras_overlap(1, 0));
  // The calibration as read: P2, P3 kept (unused by the rig), Tr skipped.
  ASSERT_EQ(reader.kitti_calibration().cameras.size(), 4u);
  EXPECT_NEAR(reader.kitti_calibration().cameras[2].center().x(), -44.0 / kFx, 1e-12);
}

TEST(KittiOdometryReader, FramesTimesAndGroundTruth) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path(), 6);
  std::unique_ptr<DatasetReader> reader = open_dataset("kitti", fake.sequence.string());
  ASSERT_EQ(reader->num_frames(), 6u);
  MultiFrame frame;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(reader->next(&frame));
    EXPECT_EQ(frame.index, static_cast<std::size_t>(i));
    EXPECT_EQ(frame.t_ns, 100'000'000LL * i);
    EXPECT_EQ(frame.camera_t_ns, (std::vector<int64_t>{frame.t_ns, frame.t_ns}));
    ASSERT_EQ(frame.images.size(), 2u);
    EXPECT_TRUE(frame.depth.empty());
    EXPECT_TRUE(frame.imu.empty());
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(frame.images[static_cast<std::size_t>(k)].type(), CV_8UC1);
      EXPECT_EQ(frame.images[static_cast<std::size_t>(k)].at<uint8_t>(3, 4), pixel_code(k, i));
    }
  }
  EXPECT_FALSE(reader->next(&frame));
  ASSERT_TRUE(reader->has_ground_truth());
  const Trajectory& gt = reader->ground_truth();
  ASSERT_EQ(gt.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(gt[static_cast<std::size_t>(i)].t_ns, 100'000'000LL * i);
    const SE3 d = true_pose(i).inverse() * gt[static_cast<std::size_t>(i)].T_w_b;
    EXPECT_LT(d.translation().norm(), 1e-7);
    EXPECT_LT(d.quaternion().vec().norm(), 1e-8);
  }
  EXPECT_EQ(fs::path(dynamic_cast<KittiOdometryReader&>(*reader).ground_truth_file()),
            fs::absolute(fake.poses).lexically_normal());
}

TEST(KittiOdometryReader, WithoutPosesHasNoGroundTruthAndTrailingSlashWorks) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path(), 3, false);
  KittiOdometryReader reader(fake.sequence.string() + "/");
  EXPECT_FALSE(reader.has_ground_truth());
  EXPECT_EQ(reader.ground_truth_file(), "");
  EXPECT_EQ(reader.num_frames(), 3u);
  EXPECT_EQ(kitti_poses_for_sequence(fake.sequence.string()), "");
}

TEST(KittiOdometryReader, LocatesPosesAndTimesInTheOfficialLayout) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path(), 3);
  EXPECT_EQ(fs::path(kitti_poses_for_sequence(fake.sequence.string() + "/")), fs::absolute(fake.poses).lexically_normal());
  EXPECT_EQ(fs::path(kitti_times_for_poses(fake.poses.string())),
            fs::absolute(fake.sequence / "times.txt").lexically_normal());
  EXPECT_TRUE(looks_like_kitti_poses(fake.poses.string()));
  EXPECT_FALSE(looks_like_kitti_poses((fake.sequence / "times.txt").string()));
  write_file(dir.path() / "tum.txt", "# t x y z qx qy qz qw\n1.0 0 0 0 0 0 0 1\n");
  EXPECT_FALSE(looks_like_kitti_poses((dir.path() / "tum.txt").string()));
  EXPECT_FALSE(looks_like_kitti_poses((dir.path() / "absent.txt").string()));
}

TEST(KittiOdometryReaderErrors, CalibMissingOrMalformed) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path(), 3);
  const fs::path calib = fake.sequence / "calib.txt";
  const std::string good = test::read_file(calib);

  fs::remove(calib);
  expect_reader_error(fake, calib, 0, "calib.txt not found");

  write_file(calib, good);
  test::replace_line(calib, 2, "P1 718.8 0 607.1 -386.1 0 718.8 185.2 0 0 0 1 0");
  expect_reader_error(fake, calib, 2, "expected 'KEY: 12 numbers'");

  write_file(calib, good);
  test::replace_line(calib, 2, "P1: 718.8 0 607.1 -386.1 0 718.8 185.2 0 0 0 1");
  expect_reader_error(fake, calib, 2, "P1: expected 12 numbers");

  write_file(calib, good);
  test::replace_line(calib, 1, "P0: 718.8 0 607.1 0 0 nan 185.2 0 0 0 1 0");
  expect_reader_error(fake, calib, 1, "not finite");

  write_file(calib, good);
  test::replace_line(calib, 1, "P0: 718.8 0 607.1 0 0 inf 185.2 0 0 0 1 0");
  expect_reader_error(fake, calib, 1, "not finite");

  write_file(calib, good);
  test::replace_line(calib, 1, "P0: 718.8 0 607.1 0 0 718.8 185.2 0 0 0 1 zero");
  expect_reader_error(fake, calib, 1, "expected a number for P0 value 12");

  write_file(calib, good);
  test::replace_line(calib, 2, "P1: -718.8 0 607.1 -386.1 0 718.8 185.2 0 0 0 1 0");
  expect_reader_error(fake, calib, 2, "P1: focal lengths must be positive");

  write_file(calib, good);
  test::replace_line(calib, 2, "P1: 718.8 0 607.1 -386.1 0 0 185.2 0 0 0 1 0");
  expect_reader_error(fake, calib, 2, "P1: focal lengths must be positive");

  write_file(calib, good);
  test::replace_line(calib, 2, "P1: 718.8 3 607.1 -386.1 0 718.8 185.2 0 0 0 1 0");
  expect_reader_error(fake, calib, 2, "expected a rectified projection matrix");

  write_file(calib, good);
  test::replace_line(calib, 2, "# P1 removed");
  expect_reader_error(fake, calib, 0, "no P1 line");

  write_file(calib, good);
  test::replace_line(calib, 2, p_line("P0", 0.0).substr(0, p_line("P0", 0.0).size() - 1));
  expect_reader_error(fake, calib, 2, "P0 given twice");
}

TEST(KittiOdometryReaderErrors, TimesMissingMalformedOrNotIncreasing) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path(), 4);
  const fs::path times = fake.sequence / "times.txt";
  const std::string good = test::read_file(times);

  fs::remove(times);
  expect_reader_error(fake, times, 0, "times.txt not found");

  write_file(times, good);
  test::replace_line(times, 3, "0.2s");
  expect_reader_error(fake, times, 3, "expected a time in seconds");

  write_file(times, good);
  test::replace_line(times, 3, "0.2 0.3");
  expect_reader_error(fake, times, 3, "expected one time in seconds per line");

  write_file(times, good);
  test::replace_line(times, 3, "1.000000e-01");
  expect_reader_error(fake, times, 3, "duplicate timestamp");

  write_file(times, good);
  test::replace_line(times, 4, "5.000000e-02");
  expect_reader_error(fake, times, 4, "out of order");

  write_file(times, "# only a comment\n");
  expect_reader_error(fake, times, 0, "no times");
}

TEST(KittiOdometryReaderErrors, ImagesMissingExtraOrOfAnotherSize) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path(), 4);
  const fs::path missing = fake.sequence / "image_1" / frame_name(2);
  fs::rename(missing, dir.path() / "moved.png");
  expect_reader_error(fake, missing, 0, "image file not found");
  fs::rename(dir.path() / "moved.png", missing);

  // An image more than times.txt has.
  cv::imwrite((fake.sequence / "image_0" / frame_name(4)).string(), cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(1)));
  expect_reader_error(fake, fake.sequence / "image_0", 0, "has 5 PNG images but");
  fs::remove(fake.sequence / "image_0" / frame_name(4));

  fs::remove_all(fake.sequence / "image_1");
  expect_reader_error(fake, fake.sequence / "image_1", 0, "folder not found");
}

TEST(KittiOdometryReaderErrors, ImageOfAnotherSizeIsReportedWhenRead) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path(), 4);
  const fs::path odd = fake.sequence / "image_1" / frame_name(2);
  cv::imwrite(odd.string(), cv::Mat(kHeight, kWidth + 2, CV_8UC1, cv::Scalar(1)));
  KittiOdometryReader reader(fake.sequence.string());
  MultiFrame frame;
  ASSERT_TRUE(reader.next(&frame));
  ASSERT_TRUE(reader.next(&frame));
  const InputError e = expect_input_error([&] { reader.next(&frame); });
  EXPECT_EQ(fs::path(e.file()), odd);
  EXPECT_NE(e.message().find("image is 42x20 but the calibration of cam1 says 40x20"), std::string::npos) << e.what();

  // A corrupt image.
  write_file(odd, "not a png");
  reader.rewind();
  ASSERT_TRUE(reader.next(&frame));
  ASSERT_TRUE(reader.next(&frame));
  const InputError corrupt = expect_input_error([&] { reader.next(&frame); });
  EXPECT_EQ(fs::path(corrupt.file()), odd);
}

TEST(KittiOdometryReaderErrors, PosesMalformedOrOtherRowCount) {
  TempDir dir;
  const FakeKitti fake = make_fake_kitti(dir.path(), 4);
  const std::string good = test::read_file(fake.poses);

  test::replace_line(fake.poses, 2, "1 0 0 0 0 1 0 0 0 0 1");
  expect_reader_error(fake, fake.poses, 2, "expected 12 numbers per line");

  write_file(fake.poses, good);
  test::replace_line(fake.poses, 3, "1 0 0 0 0 1 0 0 0 0 1 nan");
  expect_reader_error(fake, fake.poses, 3, "not finite");

  write_file(fake.poses, good);
  test::replace_line(fake.poses, 3, "2 0 0 0 0 1 0 0 0 0 1 0");
  expect_reader_error(fake, fake.poses, 3, "not a rotation matrix");

  write_file(fake.poses, good + "1 0 0 0 0 1 0 0 0 0 1 9\n");
  expect_reader_error(fake, fake.poses, 0, "has 5 poses but");
}

TEST(KittiOdometryReaderRealData, Sequence90Piece) {
  const std::string root = GEOFLOW_SHARED_DIR "/data/kitti_odometry_piece";
  const std::string sequence = root + "/sequences/90";
  if (!fs::exists(sequence + "/calib.txt") || !fs::exists(root + "/poses/90.txt")) {
    GTEST_SKIP() << "real KITTI odometry piece not found at " << root;
  }
  KittiOdometryReader reader(sequence);
  ASSERT_EQ(reader.num_frames(), 51u);
  ASSERT_EQ(reader.num_cameras(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(reader.rig().model(k).width(), 1241);
    EXPECT_EQ(reader.rig().model(k).height(), 376);
    // The published 00-02 camera group.
    EXPECT_EQ(reader.rig().model(k).intrinsics(), (std::vector<double>{718.856, 718.856, 607.1928, 185.2157}));
  }
  EXPECT_NEAR(reader.rig().T_b_c(1).translation().x(), 386.1448 / 718.856, 1e-12);  // 0.537 m
  EXPECT_NEAR(reader.rig().T_b_c(1).translation().tail<2>().norm(), 0.0, 1e-15);
  EXPECT_TRUE(reader.rig().cameras_overlap(0, 1));
  ASSERT_TRUE(reader.has_ground_truth());
  const Trajectory& gt = reader.ground_truth();
  ASSERT_EQ(gt.size(), 51u);
  EXPECT_EQ(gt.front().t_ns, 0);
  EXPECT_EQ(gt.back().t_ns, 5'000'000'000LL);
  EXPECT_LT(gt.front().T_w_b.translation().norm(), 1e-9);
  double length = 0.0;
  for (std::size_t i = 1; i < gt.size(); ++i) length += (gt[i].T_w_b.translation() - gt[i - 1].T_w_b.translation()).norm();
  // The data README says ~45 m; the poses give 51.76 m of path (5 s at ~37 km/h).
  EXPECT_NEAR(length, 51.76, 0.01);
  MultiFrame frame;
  ASSERT_TRUE(reader.next(&frame));
  ASSERT_EQ(frame.images.size(), 2u);
  EXPECT_EQ(frame.images[0].type(), CV_8UC1);
  EXPECT_EQ(frame.images[1].cols, 1241);
  EXPECT_EQ(frame.t_ns, 0);
}

// Descriptor matches a -> b that pass Lowe's ratio test.
std::vector<cv::DMatch> ratio_matches(const cv::Mat& da, const cv::Mat& db) {
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(da, db, knn, 2);
  std::vector<cv::DMatch> out;
  for (const auto& m : knn) {
    if (m.size() == 2 && m[0].distance < 0.7f * m[1].distance) out.push_back(m[0]);
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 1e9;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The conventions end to end on real images: points triangulated from the stereo pair of frame 0
// with the reader's rig, moved by the ground truth to frame 1 (1 m further) and projected with
// the rig, land on the features matched in frame 1 (measured: median 1.4 px over 65 matches). An
// inverted pose file (T_c0_w: 60 px), a wrong baseline or focal length would put them far away.
TEST(KittiOdometryReaderRealData, StereoRigAndGroundTruthAgreeWithTheImages) {
  const std::string sequence = GEOFLOW_SHARED_DIR "/data/kitti_odometry_piece/sequences/90";
  if (!fs::exists(sequence + "/calib.txt")) GTEST_SKIP() << "real KITTI odometry piece not found at " << sequence;
  KittiOdometryReader reader(sequence);
  ASSERT_TRUE(reader.has_ground_truth());
  MultiFrame f0, f1;
  ASSERT_TRUE(reader.next(&f0));
  ASSERT_TRUE(reader.next(&f1));
  cv::Ptr<cv::ORB> orb = cv::ORB::create(2000);
  std::vector<cv::KeyPoint> kl, kr, k1;
  cv::Mat dl, dr, d1;
  orb->detectAndCompute(f0.images[0], cv::noArray(), kl, dl);
  orb->detectAndCompute(f0.images[1], cv::noArray(), kr, dr);
  orb->detectAndCompute(f1.images[0], cv::noArray(), k1, d1);

  const Rig& rig = reader.rig();
  const double fx = rig.model(0).intrinsics()[0];
  const double baseline = rig.T_b_c(1).translation().x();
  // Rectified pair: matches share the row, and the right image sees points further left.
  std::vector<Eigen::Vector3d> points(kl.size(), Eigen::Vector3d::Zero());
  std::vector<bool> has_point(kl.size(), false);
  std::size_t same_row = 0, positive_disparity = 0;
  const std::vector<cv::DMatch> stereo = ratio_matches(dl, dr);
  for (const cv::DMatch& m : stereo) {
    const cv::Point2f a = kl[static_cast<std::size_t>(m.queryIdx)].pt, b = kr[static_cast<std::size_t>(m.trainIdx)].pt;
    if (std::abs(a.y - b.y) > 1.5f) continue;
    ++same_row;
    const double disparity = a.x - b.x;
    if (disparity <= 0.0) continue;
    ++positive_disparity;
    const double depth = fx * baseline / disparity;
    if (depth < 3.0 || depth > 40.0) continue;
    Eigen::Vector3d bearing;
    ASSERT_TRUE(rig.model(0).unproject(Eigen::Vector2d(a.x, a.y), &bearing));
    points[static_cast<std::size_t>(m.queryIdx)] = bearing / bearing.z() * depth;
    has_point[static_cast<std::size_t>(m.queryIdx)] = true;
  }
  ASSERT_GT(stereo.size(), 200u);
  EXPECT_GT(same_row, stereo.size() * 7 / 10);
  EXPECT_GT(positive_disparity, same_row * 9 / 10);

  const SE3& T_w_0 = reader.ground_truth()[0].T_w_b;
  const SE3& T_w_1 = reader.ground_truth()[1].T_w_b;
  EXPECT_GT((T_w_1.translation() - T_w_0.translation()).norm(), 0.9);  // ~1 m per frame
  std::vector<double> err, err_inverted;
  for (const cv::DMatch& m : ratio_matches(dl, d1)) {
    const std::size_t i = static_cast<std::size_t>(m.queryIdx);
    if (!has_point[i]) continue;
    const Eigen::Vector2d seen(k1[static_cast<std::size_t>(m.trainIdx)].pt.x, k1[static_cast<std::size_t>(m.trainIdx)].pt.y);
    Eigen::Vector2d uv;
    if (rig.project(0, T_w_1, T_w_0 * points[i], &uv)) err.push_back((uv - seen).norm());
    if (rig.project(0, T_w_1.inverse(), T_w_0.inverse() * points[i], &uv)) err_inverted.push_back((uv - seen).norm());
  }
  ASSERT_GT(err.size(), 40u);
  EXPECT_LT(median(err), 3.0);
  EXPECT_GT(median(err_inverted), 10.0);
}

}  // namespace
}  // namespace geoflow
