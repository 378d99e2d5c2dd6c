#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "backend/motion_only_ba.h"
#include "features/orb/orb_frontend.h"
#include "geometry/so3.h"
#include "sim/rig_presets.h"
#include "tracking/feature_tracker.h"
#include "tracking/sim_scene.h"
#include "tracking/stage1_tracker.h"

namespace geoflow {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A world point at body yaw/elevation (degrees) and distance, for body pose T_w_b.
Eigen::Vector3d body_point(const SE3& T_w_b, double yaw_deg, double elevation_deg,
                           double distance) {
  const double y = yaw_deg * kDeg, e = elevation_deg * kDeg;
  return T_w_b * Eigen::Vector3d(distance * std::cos(e) * std::cos(y),
                                 distance * std::cos(e) * std::sin(y), distance * std::sin(e));
}

CrossViewObservation observe(const Rig& rig, const SE3& T_w_b, MapPointId id, int camera,
                             const Eigen::Vector3d& P_w, double prediction_error = 0.0) {
  CrossViewObservation o;
  o.point = id;
  o.camera = camera;
  o.index = static_cast<int>(id);
  EXPECT_TRUE(rig.project(camera, T_w_b, P_w, &o.uv)) << "camera " << camera;
  EXPECT_TRUE(rig.model(camera).in_image(o.uv)) << "camera " << camera << " " << o.uv.transpose();
  o.prediction_error_px = prediction_error;
  return o;
}

TEST(CrossViewCheck, KeepsConsistentPairsAndRejectsAWrongCrossCameraAssociation) {
  const Rig rig = make_rig3_fisheye();
  const SE3 T_w_b(so3_exp(Eigen::Vector3d(0.1, -0.05, 0.7)), Eigen::Vector3d(1.0, 2.0, 1.5));
  const Eigen::Vector3d P = body_point(T_w_b, 45.0, 5.0, 2.0);    // front and left see it
  const Eigen::Vector3d Q = body_point(T_w_b, 60.0, -12.0, 1.5);  // another point
  const double threshold = 0.5 * kDeg;

  std::vector<CrossViewObservation> good = {observe(rig, T_w_b, 0, 0, P),
                                            observe(rig, T_w_b, 0, 1, P)};
  EXPECT_TRUE(cross_view_epipolar_check(rig, good, threshold).empty());

  // Camera 1's keypoint is really Q's: the pair violates the rig's epipolar geometry; the
  // observation further from its prediction goes.
  std::vector<CrossViewObservation> wrong = {observe(rig, T_w_b, 0, 0, P, 0.5),
                                             observe(rig, T_w_b, 0, 1, Q, 6.0)};
  EXPECT_EQ(cross_view_epipolar_check(rig, wrong, threshold), (std::vector<int>{1}));
  wrong[0].prediction_error_px = 9.0;
  EXPECT_EQ(cross_view_epipolar_check(rig, wrong, threshold), (std::vector<int>{0}));

  // Seen by all three cameras (just left of straight ahead): the one wrong observation is in
  // both inconsistent pairs and goes, whatever the prediction errors say.
  const Eigen::Vector3d F = body_point(T_w_b, 2.0, 3.0, 3.0);
  const Eigen::Vector3d G = body_point(T_w_b, -6.0, -3.0, 3.0);
  std::vector<CrossViewObservation> three = {observe(rig, T_w_b, 7, 0, F, 3.0),
                                             observe(rig, T_w_b, 7, 1, F, 3.0),
                                             observe(rig, T_w_b, 7, 2, G, 0.0)};
  EXPECT_EQ(cross_view_epipolar_check(rig, three, threshold), (std::vector<int>{2}));
  three[2] = observe(rig, T_w_b, 7, 2, F);
  EXPECT_TRUE(cross_view_epipolar_check(rig, three, threshold).empty());

  // Other points do not interact; a pixel that does not back-project is rejected.
  std::vector<CrossViewObservation> mixed = good;
  mixed.push_back(observe(rig, T_w_b, 3, 0, Q));
  CrossViewObservation corner = mixed.back();
  corner.uv = Eigen::Vector2d(1.0, 1.0);
  mixed.push_back(corner);
  EXPECT_EQ(cross_view_epipolar_check(rig, mixed, threshold), (std::vector<int>{3}));
}

// Stage 1 on rendered frames: map points at their ground-truth positions, the flow seeded at
// their projections from a pose 5 cm off, the bounded search, then motion-only BA.
struct Stage1Outcome {
  double position_error_m = 0.0;
  double rotation_error_deg = 0.0;
  std::vector<int> inliers_per_camera;
  int rejected = 0;
};

Stage1Outcome run_stage1(const std::vector<std::size_t>& black_cameras) {
  const test::SimScene& scene = test::shared_fisheye_scene();
  const Rig& rig = scene.rig();
  const std::size_t a = scene.first_moving_frame() + 4, b = a + 1;
  TrackingOptions options;
  OrbFrontend orb;
  const SE3 truth = scene.pose(b);
  const SE3 predicted(so3_exp(Eigen::Vector3d(0.002, -0.003, 0.004)) * truth.rotation(),
                      truth.translation() + Eigen::Vector3d(0.03, -0.03, 0.025));
  MotionOnlyBaProblem problem;
  problem.rig = &rig;
  problem.frame.T_w_b = predicted;
  Stage1Outcome out;
  out.inliers_per_camera.assign(rig.size(), 0);
  std::vector<int> camera_of;
  MapPointId next_id = 0;
  for (std::size_t k = 0; k < rig.size(); ++k) {
    FeatureTracker tracker(rig.model(k), options);
    tracker.add_image(scene.image(a, k));
    FeatureSet detected;
    tracker.detect(orb, {}, &detected);
    LocalMap local;
    std::vector<Eigen::Vector2f> prev;
    std::vector<MapPointId> ids;
    for (int i : select_spread_keypoints(detected.keypoints, {}, 15.0, 180, rig.model(k).width(),
                                         rig.model(k).height())) {
      MapPoint p;
      if (!scene.surface_point(a, k, detected.keypoints[i].uv.cast<double>(), &p.P_w)) continue;
      p.id = next_id++;
      local.add(p);
      prev.push_back(detected.keypoints[i].uv);
      ids.push_back(p.id);
    }
    bool black = false;
    for (std::size_t c : black_cameras) black = black || c == k;
    tracker.add_image(black ? cv::Mat(cv::Mat::zeros(scene.image(b, k).size(), CV_8UC1))
                            : scene.image(b, k));
    std::vector<Eigen::Vector2f> seeds, predicted_uv, flowed;
    std::vector<uint8_t> guided, ok;
    guided_flow_seeds(rig, k, predicted, local, ids, prev, &seeds, &guided, &predicted_uv);
    tracker.track(prev, seeds, &flowed, &ok);
    for (std::size_t i = 0; i < prev.size(); ++i) {
      if (!ok[i] || !guided[i]) continue;
      if (!within_search_radius(flowed[i], predicted_uv[i], options.search_radius_px)) {
        ++out.rejected;
        continue;
      }
      MotionOnlyObservation o;
      o.camera = static_cast<int>(k);
      o.P_w = local.find(ids[i])->P_w;
      o.uv = flowed[i].cast<double>();
      problem.observations.push_back(o);
      camera_of.push_back(static_cast<int>(k));
    }
  }
  const MotionOnlyBaReport report =
      motion_only_bundle_adjustment(&problem, motion_ba_options(options, 1.2));
  for (std::size_t j = 0; j < camera_of.size(); ++j) {
    if (!report.outlier[j]) ++out.inliers_per_camera[camera_of[j]];
  }
  const SE3 d = truth.inverse() * problem.frame.T_w_b;
  out.position_error_m = d.translation().norm();
  out.rotation_error_deg = Eigen::AngleAxisd(d.quaternion()).angle() / kDeg;
  return out;
}

TEST(Stage1, GuidedFlowAndMotionOnlyBaRecoverThePoseFromA5cmPrediction) {
  const Stage1Outcome r = run_stage1({});
  std::printf("pose error %.2f mm, %.3f deg; inliers %d %d %d; rejected by the search radius %d\n",
              1e3 * r.position_error_m, r.rotation_error_deg, r.inliers_per_camera[0],
              r.inliers_per_camera[1], r.inliers_per_camera[2], r.rejected);
  EXPECT_LT(r.position_error_m, 0.01);
  EXPECT_LT(r.rotation_error_deg, 0.2);
  for (int n : r.inliers_per_camera) EXPECT_GT(n, 80);
}

TEST(Stage1, ABlackCameraContributesNothingAndThePoseIsStillRecovered) {
  const Stage1Outcome r = run_stage1({1});
  std::printf("camera 1 black: pose error %.2f mm, %.3f deg; inliers %d %d %d\n",
              1e3 * r.position_error_m, r.rotation_error_deg, r.inliers_per_camera[0],
              r.inliers_per_camera[1], r.inliers_per_camera[2]);
  EXPECT_EQ(r.inliers_per_camera[1], 0);
  EXPECT_LT(r.position_error_m, 0.01);
  EXPECT_LT(r.rotation_error_deg, 0.2);
}

TEST(Stage1, SeedsProjectionsAndRotationCompensation) {
  const Rig rig = make_rig3_fisheye();
  const SE3 T_w_b(so3_exp(Eigen::Vector3d(0.0, 0.0, 0.3)), Eigen::Vector3d(0.5, 0.0, 1.2));
  LocalMap local;
  MapPoint p;
  p.id = 4;
  p.P_w = body_point(T_w_b, 10.0, 5.0, 2.0);
  local.add(p);
  std::vector<Eigen::Vector2f> seeds, predicted;
  std::vector<uint8_t> guided;
  const std::vector<Eigen::Vector2f> fallback = {Eigen::Vector2f(1, 2), Eigen::Vector2f(3, 4),
                                                 Eigen::Vector2f(5, 6)};
  guided_flow_seeds(rig, 0, T_w_b, local, {4, kNoMapPoint, 9}, fallback, &seeds, &guided,
                    &predicted);
  Eigen::Vector2d uv;
  ASSERT_TRUE(rig.project(0, T_w_b, p.P_w, &uv));
  EXPECT_EQ(guided, (std::vector<uint8_t>{1, 0, 0}));
  EXPECT_LT((seeds[0].cast<double>() - uv).norm(), 1e-3);
  EXPECT_EQ(seeds[1], fallback[1]);
  EXPECT_EQ(seeds[2], fallback[2]);  // unknown point id: not guided

  // A rotation about the camera's optical axis moves pixels around the image centre.
  const CameraModel& m = rig.model(0);
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.0, 0.0, 0.1));
  Eigen::Vector3d f;
  ASSERT_TRUE(m.unproject(Eigen::Vector2d(400.0, 240.0), &f));
  Eigen::Vector2d expected;
  ASSERT_TRUE(m.project(R * f, &expected));
  const std::vector<Eigen::Vector2f> turned =
      rotation_compensated_seeds(m, R, {Eigen::Vector2f(400.0f, 240.0f)});
  EXPECT_LT((turned[0].cast<double>() - expected).norm(), 1e-3);
  EXPECT_GT((turned[0] - Eigen::Vector2f(400.0f, 240.0f)).norm(), 5.0f);

  EXPECT_TRUE(within_search_radius(Eigen::Vector2f(10, 10), Eigen::Vector2f(13, 14), 5.0));
  EXPECT_FALSE(within_search_radius(Eigen::Vector2f(10, 10), Eigen::Vector2f(13, 14.1f), 5.0));
}

TEST(Stage1, ProjectedLocalPointsRespectTrackedSetAndViewingRange) {
  const Rig rig = make_rig3_fisheye();
  const SE3 T_w_b;
  LocalMap local;
  for (int i = 0; i < 4; ++i) {
    MapPoint p;
    p.id = 10 + i;
    p.P_w = body_point(T_w_b, 5.0 * i, 0.0, 2.0);
    if (i == 2) {  // seen from 5..6 m only
      p.min_distance = 5.0;
      p.max_distance = 6.0;
    }
    if (i == 3) p.normal_w = Eigen::Vector3d(-1.0, 0.0, 0.0);  // seen from the other side
    local.add(p);
  }
  const cv::Mat all(480, 640, CV_8UC1, cv::Scalar(255));
  const std::vector<ProjectedPoint> out = project_local_points(rig, 0, T_w_b, local, {11}, all);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(local.points()[out[0].local_index].id, 10);
}

}  // namespace
}  // namespace geoflow
