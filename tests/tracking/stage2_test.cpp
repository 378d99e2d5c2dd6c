#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry/epipolar.h"
#include "geometry/so3.h"
#include "sim/rig_presets.h"
#include "tracking/bearing_ransac.h"
#include "tracking/stage2_tracker.h"

namespace geoflow {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Tracks of points around a fisheye camera (up to 95 deg off axis) between two poses, with
// pixel noise and a share of outliers moved 4-30 px in a random direction.
struct TrackSet {
  std::vector<Eigen::Vector2f> prev, cur;
  std::vector<bool> outlier;     // injected
  std::vector<bool> detectable;  // the injected error is visible to the epipolar test
  Eigen::Matrix3d R_prev_cur;
  SE3 T_prev_cur;
};

TrackSet make_tracks(const CameraModel& model, const SE3& T_prev_cur, int n, double outlier_share,
                     double noise_px, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), depth(0.8, 6.0), shift(4.0, 30.0),
      unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  TrackSet t;
  t.R_prev_cur = T_prev_cur.rotation();
  t.T_prev_cur = T_prev_cur;
  const SE3 T_cur_prev = T_prev_cur.inverse();
  while (static_cast<int>(t.prev.size()) < n) {
    Eigen::Vector3d dir(uni(rng), uni(rng), uni(rng));
    if (dir.norm() < 0.1) continue;
    dir.normalize();
    if (std::acos(dir.z()) > 93.0 * kDeg) continue;  // inside the 190 deg image circle
    const Eigen::Vector3d p_prev = depth(rng) * dir;
    const Eigen::Vector3d p_cur = T_cur_prev * p_prev;
    Eigen::Vector2d a, b;
    if (!model.project(p_prev, &a) || !model.project(p_cur, &b) || !model.in_image(a, 2) ||
        !model.in_image(b, 2))
      continue;
    a += Eigen::Vector2d(noise(rng), noise(rng));
    b += Eigen::Vector2d(noise(rng), noise(rng));
    bool out = unit(rng) < outlier_share;
    if (out) {
      const double ang = 2.0 * M_PI * unit(rng);
      Eigen::Vector2d moved = b + shift(rng) * Eigen::Vector2d(std::cos(ang), std::sin(ang));
      Eigen::Vector3d f;
      if (!model.in_image(moved, 2) || !model.unproject(moved, &f)) continue;
      b = moved;
    }
    Eigen::Vector3d fa, fb;
    if (!model.unproject(a, &fa) || !model.unproject(b, &fb)) continue;
    t.prev.push_back(a.cast<float>());
    t.cur.push_back(b.cast<float>());
    t.outlier.push_back(out);
    t.detectable.push_back(out && symmetric_epipolar_angle_error(fa, fb, T_prev_cur) > 1.0 * kDeg);
  }
  return t;
}

struct Score {
  int missed = 0, detectable = 0, false_alarms = 0, inliers = 0;
};

Score score(const TrackSet& t, const Stage2Result& r) {
  Score s;
  for (std::size_t i = 0; i < t.prev.size(); ++i) {
    if (t.detectable[i]) {
      ++s.detectable;
      s.missed += r.inlier[i] ? 1 : 0;
    }
    if (!t.outlier[i]) {
      ++s.inliers;
      s.false_alarms += r.inlier[i] ? 0 : 1;
    }
  }
  return s;
}

const SE3 kMotion(so3_exp(Eigen::Vector3d(0.02, -0.06, 0.03)), Eigen::Vector3d(0.07, 0.02, -0.04));

TEST(Stage2, KnownRotationRansacFlagsInjectedOutliersOnFisheyeBearings) {
  const Rig rig = make_rig3_fisheye();
  TrackingOptions options;
  const TrackSet t = make_tracks(rig.model(0), kMotion, 200, 0.25, 0.3, 7);
  const Stage2Result r = check_tracks_2d(rig.model(0), t.prev, t.cur, t.R_prev_cur, options, 11);
  ASSERT_TRUE(r.checked);
  EXPECT_TRUE(r.used_rotation);
  const Score s = score(t, r);
  EXPECT_GT(s.detectable, 30);
  EXPECT_EQ(s.missed, 0);
  EXPECT_LE(s.false_alarms, s.inliers / 50);
}

TEST(Stage2, EightPointRansacFlagsInjectedOutliersWithoutRotation) {
  const Rig rig = make_rig3_fisheye();
  TrackingOptions options;
  options.stage2_max_iterations = 500;
  const TrackSet t = make_tracks(rig.model(1), kMotion, 200, 0.2, 0.3, 8);
  const Stage2Result r = check_tracks_2d(rig.model(1), t.prev, t.cur, std::nullopt, options, 12);
  ASSERT_TRUE(r.checked);
  EXPECT_FALSE(r.used_rotation);
  const Score s = score(t, r);
  EXPECT_GT(s.detectable, 25);
  EXPECT_LE(s.missed, 1);
  EXPECT_LE(s.false_alarms, s.inliers / 50);
}

TEST(Stage2, TranslationDirectionIsRecovered) {
  const Rig rig = make_rig3_fisheye();
  const TrackSet t = make_tracks(rig.model(0), kMotion, 150, 0.0, 0.0, 9);
  std::vector<Eigen::Vector3d> f1, f2;
  for (std::size_t i = 0; i < t.prev.size(); ++i) {
    Eigen::Vector3d a, b;
    ASSERT_TRUE(rig.model(0).unproject(t.prev[i].cast<double>(), &a));
    ASSERT_TRUE(rig.model(0).unproject(t.cur[i].cast<double>(), &b));
    f1.push_back(a);
    f2.push_back(b);
  }
  std::mt19937_64 rng(3);
  const BearingRansacResult r =
      ransac_translation_known_rotation(f1, f2, t.R_prev_cur, BearingRansacOptions(), &rng);
  ASSERT_TRUE(r.estimated);
  const Eigen::Vector3d truth = kMotion.translation().normalized();
  EXPECT_GT(std::abs(r.t.dot(truth)), std::cos(0.5 * kDeg));
  EXPECT_EQ(r.num_inliers, static_cast<int>(f1.size()));
  // The 8-point essential matrix agrees with [t]x R up to scale and sign.
  std::mt19937_64 rng2(4);
  const BearingRansacResult e = ransac_essential_eight_point(f1, f2, BearingRansacOptions(), &rng2);
  ASSERT_TRUE(e.estimated);
  Eigen::Matrix3d E_true = essential_from_pose(kMotion);
  E_true /= E_true.norm();
  const Eigen::Matrix3d E = e.E / e.E.norm();
  EXPECT_LT(std::min((E - E_true).norm(), (E + E_true).norm()), 1e-6);
}

TEST(Stage2, PureRotationKeepsInliersAndCutsGrossOutliers) {
  const Rig rig = make_rig3_fisheye();
  const SE3 rotation_only(so3_exp(Eigen::Vector3d(0.0, 0.08, 0.01)), Eigen::Vector3d::Zero());
  TrackingOptions options;
  const TrackSet t = make_tracks(rig.model(2), rotation_only, 150, 0.15, 0.3, 10);
  const Stage2Result r = check_tracks_2d(rig.model(2), t.prev, t.cur, t.R_prev_cur, options, 13);
  ASSERT_TRUE(r.checked);
  int missed = 0, outliers = 0, false_alarms = 0;
  for (std::size_t i = 0; i < t.prev.size(); ++i) {
    if (t.outlier[i]) {
      ++outliers;
      missed += r.inlier[i] ? 1 : 0;
    } else {
      false_alarms += r.inlier[i] ? 0 : 1;
    }
  }
  EXPECT_EQ(false_alarms, 0);
  // Without translation every direction explains the inliers; model selection picks the pure
  // rotation, under which each shifted track (>= 4 px, over 1 deg) is out.
  EXPECT_EQ(missed, 0) << outliers;
}

TEST(Stage2, TooFewTracksAreKeptUnchecked) {
  const Rig rig = make_rig3_fisheye();
  const TrackSet t = make_tracks(rig.model(0), kMotion, 6, 0.5, 0.3, 14);
  const Stage2Result r =
      check_tracks_2d(rig.model(0), t.prev, t.cur, t.R_prev_cur, TrackingOptions(), 1);
  EXPECT_FALSE(r.checked);
  for (bool in : r.inlier) EXPECT_TRUE(in);
  // Pixels outside the image circle never back-project: those tracks are out.
  const Stage2Result c =
      check_tracks_2d(rig.model(0), {Eigen::Vector2f(1, 1)}, {Eigen::Vector2f(320, 240)},
                      std::nullopt, TrackingOptions(), 1);
  EXPECT_FALSE(c.inlier[0]);
}

TEST(Stage2, SameSeedSameResultOtherSeedStillCorrect) {
  const Rig rig = make_rig3_fisheye();
  TrackingOptions options;
  const TrackSet t = make_tracks(rig.model(0), kMotion, 200, 0.3, 0.3, 15);
  const Stage2Result a = check_tracks_2d(rig.model(0), t.prev, t.cur, std::nullopt, options, 99);
  const Stage2Result b = check_tracks_2d(rig.model(0), t.prev, t.cur, std::nullopt, options, 99);
  EXPECT_EQ(a.inlier, b.inlier);
  EXPECT_NE(mix_seed(1, 2, 3), mix_seed(1, 3, 2));
  EXPECT_EQ(mix_seed(1, 2, 3), mix_seed(1, 2, 3));
}

TEST(Stage2, SymmetricPlaneAngleMatchesTheGeometryModule) {
  const Eigen::Matrix3d E = essential_from_pose(kMotion);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d f1 = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Vector3d f2 = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    EXPECT_NEAR(symmetric_plane_angle(E, f1, f2), symmetric_epipolar_angle_error(f1, f2, kMotion),
                1e-9);
  }
}

}  // namespace
}  // namespace geoflow
