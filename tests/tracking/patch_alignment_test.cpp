#include "features/patch_alignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "tracking/feature_tracker.h"
#include "tracking/sim_scene.h"

namespace geoflow {
namespace {

std::shared_ptr<CameraModel> pinhole() {
  return make_camera_model("pinhole-radtan", 640, 480, {400.0, 400.0, 320.0, 240.0},
                           {0.0, 0.0, 0.0, 0.0});
}

// Smooth random texture (blurred uniform noise, fixed seed): corners at every scale.
cv::Mat texture(int width, int height, uint64_t seed) {
  cv::Mat noise(height, width, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  cv::Mat out;
  cv::normalize(noise, noise, 20.0, 235.0, cv::NORM_MINMAX);
  noise.convertTo(out, CV_8U);
  return out;
}

// `anchor` warped so that pixel c + d of it lands at c + A d + t, plus a brightness offset.
cv::Mat warped(const cv::Mat& anchor, const Eigen::Vector2d& c, const Eigen::Matrix2d& A,
               const Eigen::Vector2d& t, double brightness) {
  // dst(x) = src(M x): x = c + A (p - c) + t  =>  p = c + A^-1 (x - c - t).
  const Eigen::Matrix2d Ai = A.inverse();
  const Eigen::Vector2d o = c - Ai * (c + t);
  cv::Mat M = (cv::Mat_<double>(2, 3) << Ai(0, 0), Ai(0, 1), o.x(), Ai(1, 0), Ai(1, 1), o.y());
  cv::Mat out;
  cv::warpAffine(anchor, out, M, anchor.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT);
  cv::Mat bright;
  out.convertTo(bright, CV_8U, 1.0, brightness);
  return bright;
}

TEST(PatchWarp, IdentityPoseGivesIdentityWarp) {
  const auto cam = pinhole();
  Eigen::Matrix2d A;
  Eigen::Vector2d uv;
  ASSERT_TRUE(predict_patch_warp(*cam, *cam, {100.0, 300.0}, 3.0, SE3(), &A, &uv));
  EXPECT_LT((A - Eigen::Matrix2d::Identity()).norm(), 1e-6);
  EXPECT_LT((uv - Eigen::Vector2d(100.0, 300.0)).norm(), 1e-9);
}

TEST(PatchWarp, HalvingTheRangeDoublesThePatch) {
  // The point on the optical axis at 4 m; the camera moves 2 m towards it.
  const auto cam = pinhole();
  const SE3 T_cur_anchor(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, -2.0));
  Eigen::Matrix2d A;
  Eigen::Vector2d uv;
  ASSERT_TRUE(predict_patch_warp(*cam, *cam, {320.0, 240.0}, 4.0, T_cur_anchor, &A, &uv));
  EXPECT_NEAR(A(0, 0), 2.0, 1e-3);
  EXPECT_NEAR(A(1, 1), 2.0, 1e-3);
  EXPECT_NEAR(A(0, 1), 0.0, 1e-6);
  EXPECT_LT((uv - Eigen::Vector2d(320.0, 240.0)).norm(), 1e-9);
  EXPECT_FALSE(warp_within_range(A, 0.7, 1.4));
  EXPECT_TRUE(warp_within_range(A, 0.5, 2.1));
}

TEST(PatchWarp, RollAboutTheAxisRotatesThePatch) {
  const auto cam = pinhole();
  const double angle = 0.3;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Matrix2d A;
  Eigen::Vector2d uv;
  ASSERT_TRUE(predict_patch_warp(*cam, *cam, {320.0, 240.0}, 2.0, SE3(R, Eigen::Vector3d::Zero()),
                                 &A, &uv));
  EXPECT_LT((A - R.topLeftCorner<2, 2>()).norm(), 1e-4);
}

TEST(PatchWarp, FailsForPointsThatDoNotProject) {
  const auto cam = pinhole();
  const SE3 behind(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, -5.0));
  Eigen::Matrix2d A;
  Eigen::Vector2d uv;
  EXPECT_FALSE(predict_patch_warp(*cam, *cam, {320.0, 240.0}, 2.0, behind, &A, &uv));
  EXPECT_FALSE(predict_patch_warp(*cam, *cam, {320.0, 240.0}, -1.0, SE3(), &A, &uv));
  EXPECT_FALSE(predict_patch_warp(*cam, *cam, {320.0, 240.0}, std::nan(""), SE3(), &A, &uv));
}

TEST(PatchAlignment, RecoversAKnownScaledRotatedShiftedPatch) {
  const cv::Mat anchor = texture(320, 240, 7);
  const Eigen::Vector2d c(150.3, 110.7);
  const double s = 1.25, th = 0.2;
  Eigen::Matrix2d A;
  A << s * std::cos(th), -s * std::sin(th), s * std::sin(th), s * std::cos(th);
  const Eigen::Vector2d t(4.6, -2.2);
  const cv::Mat current = warped(anchor, c, A, t, 15.0);
  const Eigen::Vector2d truth = c + t;
  PatchAlignmentOptions o;
  Eigen::Vector2d uv = truth + Eigen::Vector2d(1.3, -0.9);
  ASSERT_EQ(align_warped_patch(anchor, c, A, current, o, &uv), PatchAlignment::kAligned);
  EXPECT_LT((uv - truth).norm(), 0.03) << uv.transpose();
}

TEST(PatchAlignment, FlatTextureAndUnrelatedImagesAreRefused) {
  const cv::Mat anchor = texture(200, 200, 3);
  PatchAlignmentOptions o;
  const Eigen::Vector2d start(100.0, 100.0);
  Eigen::Vector2d uv = start;
  const cv::Mat flat(200, 200, CV_8U, cv::Scalar(128));
  EXPECT_EQ(align_warped_patch(flat, start, Eigen::Matrix2d::Identity(), anchor, o, &uv),
            PatchAlignment::kFlat);
  EXPECT_EQ(uv, start);
  const cv::Mat other = texture(200, 200, 99);
  const PatchAlignment r =
      align_warped_patch(anchor, start, Eigen::Matrix2d::Identity(), other, o, &uv);
  EXPECT_TRUE(r == PatchAlignment::kPoorMatch || r == PatchAlignment::kDiverged)
      << patch_alignment_name(r);
  EXPECT_EQ(uv, start);
  uv = Eigen::Vector2d(2.0, 100.0);  // the patch would leave the current image
  EXPECT_EQ(align_warped_patch(anchor, start, Eigen::Matrix2d::Identity(), anchor, o, &uv),
            PatchAlignment::kOutOfImage);
  EXPECT_THROW(align_warped_patch(cv::Mat(), start, Eigen::Matrix2d::Identity(), anchor, o, &uv),
               Error);
}

struct DriftErrors {
  std::vector<double> chained, anchored;  // pixel error against the true projection
};

// Chained flow against the same flow refined each frame against the first image (warp from the
// true poses and ranges), over `frames` frames from the first moving one. Errors against the
// true projections of the ray-cast points.
DriftErrors drift_of_tracks(const test::SimScene& scene, int klt_window, std::size_t frames,
                            std::size_t camera_begin, std::size_t camera_end) {
  const Rig& rig = scene.rig();
  TrackingOptions options;
  options.klt_window = klt_window;
  OrbFrontend orb;
  PatchAlignmentOptions ao;
  const std::size_t a = scene.first_moving_frame();
  DriftErrors out;
  for (std::size_t k = camera_begin; k < camera_end; ++k) {
    const CameraModel& model = rig.model(k);
    FeatureTracker tracker(model, options);
    tracker.add_image(scene.image(a, k));
    FeatureSet detected;
    tracker.detect(orb, {}, &detected);
    std::vector<Eigen::Vector2f> chained, anchored, anchor_uv;
    std::vector<Eigen::Vector3d> points;
    for (const Keypoint& kp : detected.keypoints) {
      Eigen::Vector3d P;
      if (kp.octave > 0 || !scene.surface_point(a, k, kp.uv.cast<double>(), &P)) continue;
      anchor_uv.push_back(kp.uv);
      points.push_back(P);
    }
    chained = anchor_uv;
    anchored = anchor_uv;
    std::vector<uint8_t> alive(points.size(), 1);
    const SE3 T_w_anchor = scene.pose(a) * rig.T_b_c(k);
    for (std::size_t f = a + 1; f <= a + frames; ++f) {
      tracker.add_image(scene.image(f, k));
      std::vector<Eigen::Vector2f> c_next, a_next;
      std::vector<uint8_t> c_ok, a_ok;
      tracker.track(chained, {}, &c_next, &c_ok);
      tracker.track(anchored, {}, &a_next, &a_ok);
      const SE3 T_c_w = (scene.pose(f) * rig.T_b_c(k)).inverse();
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (!alive[i]) continue;
        Eigen::Matrix2d A;
        Eigen::Vector2d uv_pred, uv = a_next[i].cast<double>();
        const double range = (T_w_anchor.inverse() * points[i]).norm();
        alive[i] = c_ok[i] && a_ok[i] && scene.visible(f, k, points[i]) &&
                   predict_patch_warp(model, model, anchor_uv[i].cast<double>(), range,
                                      T_c_w * T_w_anchor, &A, &uv_pred) &&
                   warp_within_range(A, ao.min_warp_scale, ao.max_warp_scale) &&
                   align_warped_patch(scene.image(a, k), anchor_uv[i].cast<double>(), A,
                                      scene.image(f, k), ao, &uv) == PatchAlignment::kAligned;
        chained[i] = c_next[i];
        anchored[i] = uv.cast<float>();
      }
    }
    const SE3 T_w_b = scene.pose(a + frames);
    for (std::size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d truth;
      if (!alive[i] || !rig.project(k, T_w_b, points[i], &truth)) continue;
      out.chained.push_back((chained[i].cast<double>() - truth).norm());
      out.anchored.push_back((anchored[i].cast<double>() - truth).norm());
    }
  }
  return out;
}

double median_of(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(PatchAlignment, AnchoredTracksDoNotDriftLikeChainedFlowOnRenderedFisheyes) {
  // 1.5 s of walking on the rendered room (640 x 480 fisheyes, their derived 9 px window).
  const test::SimScene& scene = test::shared_fisheye_scene();
  const DriftErrors e = drift_of_tracks(scene, 9, 30, 0, scene.rig().size());
  ASSERT_GT(e.chained.size(), 100u);
  const double mc = median_of(e.chained), ma = median_of(e.anchored);
  std::printf("after 30 frames, %zu tracks: median error chained flow %.3f px, anchored %.3f px\n",
              e.chained.size(), mc, ma);
  EXPECT_LT(ma, 0.6 * mc);
  EXPECT_LT(ma, 0.3);
}

}  // namespace
}  // namespace geoflow
