// Monocular visual-only loop closing on a hand-made map with scale drift: a ring of keyframes
// (one pinhole camera looking out at a cylindrical wall) whose map shrinks by 20% along the way;
// the last keyframe re-made the first keyframe's points at its own scale. The Sim(3) verifier
// measures that scale, the 7-DoF correction removes the drift (the SE(3) one cannot), and global
// BA refines both. Errors are of keyframe positions after a Sim(3) alignment to the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "camera/camera_factory.h"
#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "geometry/so3.h"
#include "geometry/umeyama.h"
#include "loop/loop_correction.h"
#include "loop/loop_global_ba.h"
#include "loop/loop_verifier.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

Rig make_forward_pinhole_rig() {
  // Body x forward, y left, z up; camera z forward, x right, y down; the camera at the body
  // origin, so that scaling a keyframe's points about it keeps their pixels.
  Eigen::Matrix3d R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", 752, 480, {300.0, 300.0, 375.5, 239.5}, {0, 0, 0, 0}),
                  SE3(R_b_c, Eigen::Vector3d::Zero())});
  return rig;
}

struct MonoRing {
  static constexpr int kKeyframes = 40;
  static constexpr int kPointsPerKeyframe = 60;
  const Rig rig = make_forward_pinhole_rig();
  Map map;
  std::vector<KeyFrameId> ids;
  std::vector<SE3> truth;
  std::vector<double> scale;  // map distances over true distances around each keyframe
  std::vector<MapPointId> points;
  std::vector<Eigen::Vector3d> points_truth;

  // Keyframe i's map scale falls linearly from 1 to final_scale; each odometry step also turns
  // by a small rotation error. Keyframe i makes its own points on the wall ahead of it (the last
  // one re-makes the first one's, as an unclosed loop does), observed by the keyframes i-2..i+2
  // that see them, with binary descriptors (a few bits flipped per observation).
  MonoRing(double final_scale, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> pixel_noise(0.0, 0.3);
    const int n = kKeyframes;
    std::vector<SE3> est;
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * kPi * i / n;
      truth.push_back(
          SE3(so3_exp(Eigen::Vector3d(0.0, 0.0, a)), Eigen::Vector3d(4.0 * std::cos(a), 4.0 * std::sin(a), 1.5)));
      scale.push_back(1.0 + (final_scale - 1.0) * i / (n - 1));
      if (i == 0) {
        est.push_back(truth[0]);
        continue;
      }
      SE3 step = truth[static_cast<std::size_t>(i - 1)].inverse() * truth[static_cast<std::size_t>(i)];
      step.translation() *= scale.back();
      est.push_back(est.back() * step *
                    SE3(so3_exp(Eigen::Vector3d(0.0005, -0.0003, 0.0015)), Eigen::Vector3d::Zero()));
    }
    // Physical points: per keyframe, on the wall (radius 8 m) within +-0.15 rad of its heading.
    std::vector<std::vector<Eigen::Vector3d>> wall(static_cast<std::size_t>(n));
    std::vector<std::vector<cv::Mat>> descriptor(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      if (i == n - 1) {  // the loop: the first keyframe's place again
        wall.back() = wall.front();
        descriptor.back() = descriptor.front();
        continue;
      }
      for (int j = 0; j < kPointsPerKeyframe; ++j) {
        const double theta = 2.0 * kPi * i / n + 0.3 * (u(rng) - 0.5);
        wall[static_cast<std::size_t>(i)].emplace_back(8.0 * std::cos(theta), 8.0 * std::sin(theta),
                                                       0.5 + 2.0 * u(rng));
        cv::Mat d(1, 32, CV_8U);
        for (int b = 0; b < 32; ++b) d.at<uint8_t>(0, b) = static_cast<uint8_t>(rng() & 0xff);
        descriptor[static_cast<std::size_t>(i)].push_back(d);
      }
    }
    // Observations: keyframe k sees the points of keyframes k-2..k+2 inside its image.
    struct Observation {
      int maker, index;
    };
    std::vector<std::vector<Observation>> seen(static_cast<std::size_t>(n));
    std::vector<std::vector<Eigen::Vector2d>> pixels(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      for (int i = std::max(0, k - 2); i <= std::min(n - 1, k + 2); ++i) {
        for (int j = 0; j < kPointsPerKeyframe; ++j) {
          Eigen::Vector2d uv;
          if (!rig.project(0, truth[static_cast<std::size_t>(k)],
                           wall[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)], &uv) ||
              !rig.model(0).in_image(uv, 5.0)) {
            continue;
          }
          seen[static_cast<std::size_t>(k)].push_back({i, j});
          pixels[static_cast<std::size_t>(k)].push_back(uv + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng)));
        }
      }
    }
    for (int k = 0; k < n; ++k) {
      auto kf = std::make_unique<KeyFrame>();
      kf->t_ns = static_cast<int64_t>(k) * 500000000;
      kf->T_w_b = est[static_cast<std::size_t>(k)];
      kf->fixed = k == 0;
      kf->cameras.resize(1);
      FeatureSet& f = kf->cameras[0].features;
      f.image_width = 752;
      f.image_height = 480;
      f.levels = 8;
      f.scale_factor = 1.2f;
      f.descriptors = cv::Mat(static_cast<int>(seen[static_cast<std::size_t>(k)].size()), 32, CV_8U);
      std::vector<int> all;
      for (std::size_t o = 0; o < seen[static_cast<std::size_t>(k)].size(); ++o) {
        Keypoint kp;
        kp.uv = pixels[static_cast<std::size_t>(k)][o].cast<float>();
        f.keypoints.push_back(kp);
        const Observation& ob = seen[static_cast<std::size_t>(k)][o];
        cv::Mat d = descriptor[static_cast<std::size_t>(ob.maker)][static_cast<std::size_t>(ob.index)].clone();
        for (int flip = 0; flip < 3; ++flip)
          d.at<uint8_t>(0, static_cast<int>(rng() % 32)) ^= static_cast<uint8_t>(1u << (rng() % 8));
        d.copyTo(f.descriptors.row(static_cast<int>(o)));
        all.push_back(static_cast<int>(o));
      }
      f.global.bow[0] = 1.0;
      f.global.bow_features[0] = all;  // one vocabulary node: every keypoint may match
      kf->cameras[0].resize_associations();
      ids.push_back(map.add_keyframe(std::move(kf)));
    }
    map.set_rig(std::make_shared<const Rig>(rig));
    // Points, placed by their maker's drifted pose at its scale (as its triangulation would).
    for (int i = 0; i < n; ++i) {
      std::vector<MapPointId> made(kPointsPerKeyframe, kNoMapPoint);
      for (int j = 0; j < kPointsPerKeyframe; ++j) {
        const Eigen::Vector3d& P = wall[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
        auto p = std::make_unique<MapPoint>();
        p->P_w = est[static_cast<std::size_t>(i)] *
                 (scale[static_cast<std::size_t>(i)] * (truth[static_cast<std::size_t>(i)].inverse() * P));
        p->descriptor = descriptor[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
        p->first_keyframe = ids[static_cast<std::size_t>(i)];
        made[static_cast<std::size_t>(j)] = map.add_point(std::move(p));
      }
      for (int k = 0; k < n; ++k) {
        for (std::size_t o = 0; o < seen[static_cast<std::size_t>(k)].size(); ++o) {
          if (seen[static_cast<std::size_t>(k)][o].maker != i) continue;
          map.add_observation(made[static_cast<std::size_t>(seen[static_cast<std::size_t>(k)][o].index)],
                              ids[static_cast<std::size_t>(k)], 0, static_cast<int>(o));
        }
      }
      for (int j = 0; j < kPointsPerKeyframe; ++j) {
        if (map.point(made[static_cast<std::size_t>(j)])->observations.empty()) {
          map.erase_point(made[static_cast<std::size_t>(j)]);
          continue;
        }
        points.push_back(made[static_cast<std::size_t>(j)]);
        points_truth.push_back(wall[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
      }
    }
  }

  KeyFrameId query() const { return ids.back(); }
  KeyFrameId candidate() const { return ids.front(); }

  // Keyframe-position RMSE after the Sim(3) alignment of the positions to the truth, and the
  // points' RMSE under that same alignment.
  struct Errors {
    double keyframes_m = 0.0;
    double points_m = 0.0;
  };
  Errors errors() const {
    std::vector<Eigen::Vector3d> est, gt;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      est.push_back(map.keyframe(ids[i])->T_w_b.translation());
      gt.push_back(truth[i].translation());
    }
    const AlignmentResult a = align_umeyama(est, gt, true);
    Errors e;
    e.keyframes_m = a.rmse;
    double sum = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const MapPoint* p = map.point(points[i]);
      if (p == nullptr || p->bad) continue;
      sum += (a.transform.apply(p->P_w) - points_truth[i]).squaredNorm();
      ++count;
    }
    e.points_m = count > 0 ? std::sqrt(sum / count) : 0.0;
    return e;
  }
};

LoopVerifierOptions uncapped_verifier() {
  LoopVerifierOptions o;
  o.ba.max_solver_time_s = 1e9;
  o.sim3.seed = 7;
  o.pnp.seed = 7;
  return o;
}

LoopConstraint constraint_of(const MonoRing& ring, const LoopVerification& v) {
  LoopConstraint loop;
  loop.query = ring.query();
  loop.candidate = ring.candidate();
  loop.T_w_query = v.T_w_b;
  loop.scale = v.scale;
  loop.matches = v.matches;
  return loop;
}

TEST(MonocularLoop, Sim3VerificationMeasuresTheScaleDrift) {
  MonoRing ring(0.8, 21);
  const OrbFrontend orb;
  const LoopVerifier verifier(orb, ring.rig, uncapped_verifier());
  const LoopVerification v = verifier.verify_keyframe_sim3(ring.map, ring.query(), ring.candidate());
  ASSERT_TRUE(v.accepted) << v.reason;
  const double expected_scale = 1.0 / ring.scale.back();  // the query's points must grow by 1 / 0.8
  const double position_error = (v.T_w_b.translation() - ring.truth.back().translation()).norm();
  const double rotation_error_deg = v.T_w_b.quaternion().angularDistance(ring.truth.back().quaternion()) * 180.0 / kPi;
  std::printf(
      "Sim(3) verification: %d descriptor matches, %d Sim(3) inliers, %d final inliers, scale %.4f "
      "(expected %.4f), pose error %.1f mm / %.3f deg, %.1f ms\n",
      v.num_descriptor_matches, v.num_pnp_inliers, v.num_inliers, v.scale, expected_scale, 1e3 * position_error,
      rotation_error_deg, 1e3 * v.seconds);
  EXPECT_NEAR(v.scale, expected_scale, 0.02 * expected_scale);
  EXPECT_LT(position_error, 0.03);
  EXPECT_LT(rotation_error_deg, 0.3);
  EXPECT_GE(v.num_inliers, verifier.options().min_inliers);
  // Every final match pairs a query keypoint with one of the candidate's (first keyframe's) points.
  for (const PointMatch& m : v.matches) {
    const MapPoint* p = ring.map.point(m.point);
    ASSERT_NE(p, nullptr);
    EXPECT_LE(p->first_keyframe, ring.ids[2]);
  }

  // PnP verification finds the pose too, but no scale: the SE(3) path's constraint.
  const LoopVerification pnp = verifier.verify_keyframe(ring.map, ring.query(), ring.candidate());
  ASSERT_TRUE(pnp.accepted) << pnp.reason;
  EXPECT_EQ(pnp.scale, 1.0);
  EXPECT_LT((pnp.T_w_b.translation() - ring.truth.back().translation()).norm(), 0.03);
}

TEST(MonocularLoop, Sim3VerificationRejectsBadInputAndTheWrongPlace) {
  MonoRing ring(0.8, 23);
  const OrbFrontend orb;
  const LoopVerifier verifier(orb, ring.rig, uncapped_verifier());
  EXPECT_THROW(verifier.verify_keyframe_sim3(ring.map, 999, ring.candidate()), Error);
  EXPECT_THROW(verifier.verify_keyframe_sim3(ring.map, ring.query(), 999), Error);
  // The far side of the ring shares no scene with the query: no matches, a clean rejection.
  const LoopVerification far = verifier.verify_keyframe_sim3(ring.map, ring.query(), ring.ids[20]);
  EXPECT_FALSE(far.accepted);
  EXPECT_FALSE(far.reason.empty());
  EXPECT_EQ(far.scale, 1.0);
  // A keyframe whose query has no map points of its own: nothing 3-D to align.
  const KeyFrameId bare = ring.ids[30];
  for (MapPointId& pid : ring.map.keyframe(bare)->cameras[0].point_ids) pid = kNoMapPoint;
  const LoopVerification none = verifier.verify_keyframe_sim3(ring.map, bare, ring.ids[29]);
  EXPECT_FALSE(none.accepted);
  EXPECT_NE(none.reason.find("between map points"), std::string::npos) << none.reason;
}

TEST(MonocularLoop, SevenDofCorrectionRemovesScaleDriftThatSixDofCannot) {
  const OrbFrontend orb;
  MonoRing seven(0.8, 21), six(0.8, 21);
  const MonoRing::Errors before = seven.errors();
  const LoopVerifier verifier(orb, seven.rig, uncapped_verifier());
  const LoopVerification v7 = verifier.verify_keyframe_sim3(seven.map, seven.query(), seven.candidate());
  const LoopVerification v6 = verifier.verify_keyframe(six.map, six.query(), six.candidate());
  ASSERT_TRUE(v7.accepted) << v7.reason;
  ASSERT_TRUE(v6.accepted) << v6.reason;

  LoopCorrectionOptions options;
  options.covisibility_edge_min_shared = 15;
  options.pose_graph.max_solver_time_s = 1e9;
  options.four_dof = false;
  options.seven_dof = true;
  const LoopCorrectionReport r7 = correct_loop(&seven.map, constraint_of(seven, v7), options);
  options.seven_dof = false;
  const LoopCorrectionReport r6 = correct_loop(&six.map, constraint_of(six, v6), options);
  ASSERT_TRUE(r7.applied);
  ASSERT_TRUE(r6.applied);
  const MonoRing::Errors after7 = seven.errors(), after6 = six.errors();

  BaOptions ba;
  ba.max_iterations = 20;
  ba.max_solver_time_s = 1e9;
  global_bundle_adjust_map(&seven.map, seven.rig, false, ba);
  global_bundle_adjust_map(&six.map, six.rig, false, ba);
  const MonoRing::Errors ba7 = seven.errors(), ba6 = six.errors();
  std::printf(
      "monocular ring, scale 1 -> 0.8: keyframe RMSE (Sim(3)-aligned) %.3f m, points %.3f m\n"
      "  7-DoF: %.3f m, points %.3f m (scales %.3f..%.3f, %d fused); after global BA %.3f m, points %.3f m\n"
      "  6-DoF: %.3f m, points %.3f m; after global BA %.3f m, points %.3f m\n",
      before.keyframes_m, before.points_m, after7.keyframes_m, after7.points_m, r7.min_scale, r7.max_scale,
      r7.points_fused, ba7.keyframes_m, ba7.points_m, after6.keyframes_m, after6.points_m, ba6.keyframes_m,
      ba6.points_m);
  EXPECT_GT(before.keyframes_m, 0.2);  // the drift is real
  EXPECT_LT(after7.keyframes_m, 0.5 * before.keyframes_m);
  EXPECT_LT(after7.keyframes_m, 0.05);
  EXPECT_LT(after7.points_m, 0.1);
  EXPECT_LT(after7.keyframes_m, 0.5 * after6.keyframes_m);  // SE(3) cannot undo the scale drift
  EXPECT_GT(r7.max_scale, 1.2);                             // the query's side grew by ~1 / 0.8
  EXPECT_GT(r7.points_fused, 20);
  EXPECT_LT(ba7.keyframes_m, 0.05);
}

TEST(MonocularLoop, SevenDofRejectsABadScale) {
  MonoRing ring(0.8, 22);
  LoopConstraint loop;
  loop.query = ring.query();
  loop.candidate = ring.candidate();
  loop.T_w_query = ring.truth.back();
  loop.scale = 0.0;
  LoopCorrectionOptions options;
  options.seven_dof = true;
  EXPECT_THROW(correct_loop(&ring.map, loop, options), Error);
}

}  // namespace
}  // namespace geoflow
