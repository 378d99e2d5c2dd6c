// Geometric consistency of rendered datasets as read back from disk: ground-truth surface
// points projected through the read calibration and ground-truth poses land on image locations
// whose local patches agree across frames and across cameras (pinhole and fisheye).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "io/euroc_reader.h"
#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"
#include "sim/world.h"

namespace geoflow {
namespace {
namespace fs = std::filesystem;

constexpr int kHalf = 5;  // 11x11 patches

struct Dataset {
  SequenceSpec spec;
  std::unique_ptr<EurocReader> reader;
  std::vector<MultiFrame> frames;
  std::map<int64_t, SE3> poses;  // read ground truth
  fs::path dir;
};

std::unique_ptr<Dataset> render_and_read(const std::string& preset) {
  auto d = std::make_unique<Dataset>();
  SequenceOptions o;
  o.seconds = 2.4;
  o.camera_rate_hz = 2.5;
  o.image_scale = 0.5;
  o.texels_per_metre = 150.0;
  o.seed = 11;
  d->spec = make_sequence_preset(preset, o);
  d->dir = fs::temp_directory_path() / ("geoflow_patch_" + preset + "_" + std::to_string(::getpid()));
  fs::remove_all(d->dir);
  render_sequence(d->spec, d->dir.string());
  d->reader = std::make_unique<EurocReader>(d->dir.string());
  MultiFrame f;
  while (d->reader->next(&f)) d->frames.push_back(f);
  for (const StampedPose& p : d->reader->ground_truth()) d->poses[p.t_ns] = p.T_w_b;
  return d;
}

const Dataset& pinhole() {
  static const std::unique_ptr<Dataset> d = render_and_read("room-stereo");
  return *d;
}
const Dataset& fisheye() {
  static const std::unique_ptr<Dataset> d = render_and_read("room-rig3-fisheye");
  return *d;
}

double ncc(const cv::Mat& a, const cv::Mat& b) {
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a, ma, sa);
  cv::meanStdDev(b, mb, sb);
  if (sa[0] < 1e-6 || sb[0] < 1e-6) return 0.0;
  cv::Mat da = a - ma[0], db = b - mb[0];
  return da.dot(db) / (static_cast<double>(a.total()) * sa[0] * sb[0]);
}

cv::Mat patch(const cv::Mat& image, const Eigen::Vector2d& uv) {
  cv::Mat out;
  cv::getRectSubPix(image, cv::Size(2 * kHalf + 1, 2 * kHalf + 1), cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())), out, CV_32F);
  return out;
}

// Where camera k of pose T_w_b sees P unoccluded, not at a grazing angle, inside the image
// with room for a patch.
bool sees(const World& world, const Rig& rig, std::size_t k, const SE3& T_w_b, const Eigen::Vector3d& P,
          Eigen::Vector2d* uv) {
  const SE3 T_w_c = T_w_b * rig.T_b_c(k);
  if (!rig.project(k, T_w_b, P, uv) || !rig.model(k).in_image(*uv, kHalf + 2)) return false;
  const Eigen::Vector3d ray = P - T_w_c.translation();
  RayHit hit;
  if (!world.intersect(T_w_c.translation(), ray, &hit)) return false;
  if (std::abs(hit.distance - ray.norm()) > 1e-4 * ray.norm() + 1e-6) return false;  // occluded
  return std::abs(ray.normalized().dot(hit.normal_w)) > 0.35;
}

// The patch of camera B transferred through the geometry onto camera A's 11x11 grid around uvA:
// each pixel of A is cast into the world and its hit projected into B and sampled there.
bool transferred_patch(const Dataset& d, std::size_t ka, const SE3& Ta, const Eigen::Vector2d& uv_a, std::size_t kb,
                       const SE3& Tb, const SE3& T_b_cb, const cv::Mat& image_b, cv::Mat* out) {
  const Rig& rig = d.reader->rig();
  const SE3 T_w_ca = Ta * rig.T_b_c(ka);
  const SE3 T_cb_w = (Tb * T_b_cb).inverse();
  *out = cv::Mat(2 * kHalf + 1, 2 * kHalf + 1, CV_32F);
  for (int dv = -kHalf; dv <= kHalf; ++dv) {
    for (int du = -kHalf; du <= kHalf; ++du) {
      Eigen::Vector3d b;
      if (!rig.model(ka).unproject(uv_a + Eigen::Vector2d(du, dv), &b)) return false;
      RayHit hit;
      if (!d.spec.world.intersect(T_w_ca.translation(), T_w_ca.rotation() * b, &hit)) return false;
      Eigen::Vector2d uv_b;
      if (!rig.model(kb).project(T_cb_w * hit.point_w, &uv_b) || !rig.model(kb).in_image(uv_b, 1)) return false;
      cv::Mat px;
      cv::getRectSubPix(image_b, cv::Size(1, 1), cv::Point2f(static_cast<float>(uv_b.x()), static_cast<float>(uv_b.y())), px, CV_32F);
      out->at<float>(dv + kHalf, du + kHalf) = px.at<float>(0, 0);
    }
  }
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct Scores {
  std::vector<double> direct, shifted, transferred, wrong_extrinsics;
};

// Compares frames fa/fb of cameras ka/kb on ground-truth surface points.
Scores compare(const Dataset& d, std::size_t fa, std::size_t ka, std::size_t fb, std::size_t kb) {
  const Rig& rig = d.reader->rig();
  const MultiFrame& A = d.frames.at(fa);
  const MultiFrame& B = d.frames.at(fb);
  const SE3& Ta = d.poses.at(A.t_ns);
  const SE3& Tb = d.poses.at(B.t_ns);
  // A camera B mounted 2 degrees off: the control that the check can fail.
  const SE3 wrong = rig.T_b_c(kb) * SE3(Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitY()).toRotationMatrix(), Eigen::Vector3d::Zero());
  Scores s;
  for (const Eigen::Vector3d& P : sample_surface_points(d.spec.world, 3000, 99)) {
    Eigen::Vector2d uv_a, uv_b;
    if (!sees(d.spec.world, rig, ka, Ta, P, &uv_a) || !sees(d.spec.world, rig, kb, Tb, P, &uv_b)) continue;
    const cv::Mat pa = patch(A.images[ka], uv_a);
    s.direct.push_back(ncc(pa, patch(B.images[kb], uv_b)));
    s.shifted.push_back(ncc(pa, patch(B.images[kb], uv_b + Eigen::Vector2d(4.0, 3.0))));
    cv::Mat pt;
    if (transferred_patch(d, ka, Ta, uv_a, kb, Tb, rig.T_b_c(kb), B.images[kb], &pt)) s.transferred.push_back(ncc(pa, pt));
    if (transferred_patch(d, ka, Ta, uv_a, kb, Tb, wrong, B.images[kb], &pt)) s.wrong_extrinsics.push_back(ncc(pa, pt));
  }
  std::printf("  frames %zu/%zu cams %zu/%zu: %zu points, median NCC direct %.3f shifted %.3f transferred %.3f "
              "wrong extrinsics %.3f\n",
              fa, fb, ka, kb, s.direct.size(), median(s.direct), median(s.shifted), median(s.transferred),
              median(s.wrong_extrinsics));
  return s;
}

void expect_moving(const Dataset& d) {
  ASSERT_EQ(d.frames.size(), 7u);  // 0, 0.4, ..., 2.4 s
  // After the static first second the body moves.
  const SE3& a = d.poses.at(d.frames[3].t_ns);
  const SE3& b = d.poses.at(d.frames[6].t_ns);
  EXPECT_GT((a.translation() - b.translation()).norm() + (a.inverse() * b).log().tail<3>().norm(), 0.1);
}

// One test per camera type, so that each renders its dataset once.
TEST(PatchConsistency, PinholePatchesMatchAcrossFramesAndCameras) {
  const Dataset& d = pinhole();
  expect_moving(d);
  // Consecutive frames of one camera: patches at the projections match directly, and not
  // 5 px away.
  const Scores s = compare(d, 5, 0, 6, 0);
  ASSERT_GT(s.direct.size(), 60u);
  EXPECT_GT(median(s.direct), 0.9);
  EXPECT_LT(median(s.shifted), 0.5);
  EXPECT_GT(median(s.transferred), 0.95);
  // Over a longer baseline the geometric transfer still matches.
  const Scores far = compare(d, 3, 0, 6, 0);
  ASSERT_GT(far.transferred.size(), 40u);
  EXPECT_GT(median(far.transferred), 0.95);
  // The stereo pair at one time; a 2 degree extrinsic error breaks the match.
  const Scores stereo = compare(d, 6, 0, 6, 1);
  ASSERT_GT(stereo.direct.size(), 60u);
  EXPECT_GT(median(stereo.direct), 0.9);
  EXPECT_GT(median(stereo.transferred), 0.95);
  EXPECT_LT(median(stereo.wrong_extrinsics), 0.5);
}

TEST(PatchConsistency, FisheyePatchesMatchAcrossFramesAndCameras) {
  const Dataset& d = fisheye();
  expect_moving(d);
  for (std::size_t k = 0; k < 3; ++k) {
    const Scores s = compare(d, 5, k, 6, k);
    ASSERT_GT(s.direct.size(), 100u) << "cam" << k;
    EXPECT_GT(median(s.direct), 0.9) << "cam" << k;
    EXPECT_LT(median(s.shifted), 0.5) << "cam" << k;
    EXPECT_GT(median(s.transferred), 0.95) << "cam" << k;
    EXPECT_LT(median(s.wrong_extrinsics), 0.5) << "cam" << k;
  }
  // Front (cam0) and left/right (cam1/cam2) fisheyes, 90 degrees apart, overlap by ~100
  // degrees; the geometric transfer undoes the different distortion and orientation.
  for (std::size_t kb : {1u, 2u}) {
    const Scores s = compare(d, 6, 0, 6, kb);
    ASSERT_GT(s.transferred.size(), 40u) << "cam" << kb;
    EXPECT_GT(median(s.transferred), 0.95) << "cam" << kb;
    EXPECT_LT(median(s.wrong_extrinsics), 0.5) << "cam" << kb;
  }
}

}  // namespace
}  // namespace geoflow
