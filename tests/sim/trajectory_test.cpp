#include "sim/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/error.h"
#include "geometry/so3.h"
#include "sim/world.h"

namespace geoflow {
namespace {

constexpr int64_t kSecond = 1000000000;

struct Case {
  const char* name;
  std::unique_ptr<SimTrajectory> trajectory;
};

std::vector<Case> all_cases(uint64_t seed) {
  std::vector<Case> cases;
  cases.push_back({"room handheld", make_room_trajectory(MotionStyle::kHandheld, 30.0, seed)});
  cases.push_back({"room aggressive", make_room_trajectory(MotionStyle::kAggressive, 30.0, seed)});
  cases.push_back(
      {"corridor handheld", make_corridor_loop_trajectory(MotionStyle::kHandheld, 80.0, seed)});
  cases.push_back({"corridor aggressive",
                   make_corridor_loop_trajectory(MotionStyle::kAggressive, 40.0, seed)});
  cases.push_back({"room rpy", make_room_rpy_trajectory(10.0, seed)});
  cases.push_back({"street", make_street_trajectory(20.0, seed)});
  return cases;
}

// Central differences of the pose and of the analytic rates against the analytic derivatives.
TEST(TrajectoryTest, AnalyticDerivativesMatchNumericDifferentiation) {
  const int64_t h = 100000;  // 0.1 ms
  const double h_s = 1e-9 * h;
  for (uint64_t seed : {1ull, 7ull}) {
    for (const Case& c : all_cases(seed)) {
      const SimTrajectory& traj = *c.trajectory;
      // Times spread over the motion, including the static start, the blend and its end.
      std::vector<int64_t> times = {kSecond / 2,         kSecond + 1000,   kSecond * 3 / 2,
                                    2 * kSecond,         3 * kSecond - 1000, 3 * kSecond + 1000};
      for (int i = 0; i < 40; ++i) times.push_back(traj.start_ns() + (i * traj.end_ns()) / 40 + 12345);
      for (int64_t t : times) {
        const BodyState s = traj.at(t), sm = traj.at(t - h), sp = traj.at(t + h);
        const Eigen::Vector3d v_num = (sp.T_w_b.translation() - sm.T_w_b.translation()) / (2 * h_s);
        const Eigen::Vector3d a_num = (sp.v_w - sm.v_w) / (2 * h_s);
        const Eigen::Vector3d a_num2 = (sp.T_w_b.translation() - 2 * s.T_w_b.translation() +
                                        sm.T_w_b.translation()) / (h_s * h_s);
        const Eigen::Vector3d w_num =
            so3_log(Eigen::Matrix3d(sm.T_w_b.rotation().transpose() * sp.T_w_b.rotation())) /
            (2 * h_s);
        const Eigen::Vector3d alpha_num = (sp.omega_b - sm.omega_b) / (2 * h_s);
        EXPECT_LT((s.v_w - v_num).norm(), 1e-6) << c.name << " t=" << t;
        EXPECT_LT((s.a_w - a_num).norm(), 1e-5) << c.name << " t=" << t;
        EXPECT_LT((s.a_w - a_num2).norm(), 2e-3) << c.name << " t=" << t;  // 1e-16 / h^2 rounding
        EXPECT_LT((s.omega_b - w_num).norm(), 1e-6) << c.name << " t=" << t;
        EXPECT_LT((s.alpha_b - alpha_num).norm(), 1e-5) << c.name << " t=" << t;
        EXPECT_EQ(s.t_ns, t);
      }
    }
  }
}

TEST(TrajectoryTest, HandheldIsExactlyStaticForTheFirstSecond) {
  for (uint64_t seed : {0ull, 3ull, 8ull}) {
    std::vector<std::unique_ptr<SimTrajectory>> trajectories;
    trajectories.push_back(make_room_trajectory(MotionStyle::kHandheld, 20.0, seed, 5 * kSecond));
    trajectories.push_back(
        make_corridor_loop_trajectory(MotionStyle::kHandheld, 60.0, seed, 5 * kSecond));
    for (const auto& traj : trajectories) {
      const BodyState first = traj->at(traj->start_ns());
      for (int64_t dt = 0; dt <= kSecond; dt += kSecond / 200) {
        const BodyState s = traj->at(traj->start_ns() + dt);
        EXPECT_EQ(s.v_w, Eigen::Vector3d::Zero());
        EXPECT_EQ(s.a_w, Eigen::Vector3d::Zero());
        EXPECT_EQ(s.omega_b, Eigen::Vector3d::Zero());
        EXPECT_EQ(s.alpha_b, Eigen::Vector3d::Zero());
        EXPECT_EQ(s.T_w_b.translation(), first.T_w_b.translation());
        EXPECT_EQ(s.T_w_b.quaternion().coeffs(), first.T_w_b.quaternion().coeffs());
      }
      // Right after the static part, motion starts smoothly: tiny at first, moving later.
      const BodyState just_after = traj->at(traj->start_ns() + kSecond + kSecond / 100);
      EXPECT_GT(just_after.a_w.norm(), 0.0);
      EXPECT_LT(just_after.a_w.norm(), 1e-3);
      EXPECT_LT(just_after.omega_b.norm(), 1e-4);
      const BodyState later = traj->at(traj->start_ns() + 5 * kSecond);
      EXPECT_GT(later.v_w.norm(), 0.2);
    }
  }
  // Aggressive motion moves from the first instant.
  EXPECT_GT(make_room_trajectory(MotionStyle::kAggressive, 10.0, 2)->at(0).v_w.norm(), 0.5);
}

TEST(TrajectoryTest, RoomTrajectoryStaysInsideWithSensibleDepth) {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    const World world = make_room_world(seed);
    for (MotionStyle style : {MotionStyle::kHandheld, MotionStyle::kAggressive}) {
      const auto traj = make_room_trajectory(style, 60.0, seed);
      EXPECT_EQ(traj->start_ns(), 0);
      EXPECT_EQ(traj->end_ns(), 60 * kSecond);
      double speed_sum = 0.0, max_speed = 0.0, max_rate = 0.0;
      int n = 0;
      for (int64_t t = 4 * kSecond; t <= traj->end_ns(); t += kSecond / 50) {
        const BodyState s = traj->at(t);
        const Eigen::Vector3d p = s.T_w_b.translation();
        EXPECT_LE(std::abs(p.x()), kRoomHalfX - 1.0);
        EXPECT_LE(std::abs(p.y()), kRoomHalfY - 1.0);
        EXPECT_GE(p.z(), 1.2);
        EXPECT_LE(p.z(), 1.9);
        // Looking forward (body x), the first surface is at a sensible depth.
        RayHit hit;
        ASSERT_TRUE(world.intersect(p, s.T_w_b.rotation().col(0), &hit));
        EXPECT_GE(hit.distance, 0.8);
        EXPECT_LE(hit.distance, 8.0);
        // Up stays up: no flips.
        EXPECT_GT(s.T_w_b.rotation()(2, 2), 0.9);
        speed_sum += s.v_w.norm();
        max_speed = std::max(max_speed, s.v_w.norm());
        max_rate = std::max(max_rate, s.omega_b.norm());
        ++n;
      }
      const double mean_speed = speed_sum / n;
      if (style == MotionStyle::kHandheld) {
        EXPECT_GT(mean_speed, 0.5);
        EXPECT_LT(mean_speed, 1.0);
        EXPECT_LT(max_rate, 1.5);
      } else {
        EXPECT_GT(mean_speed, 1.6);
        EXPECT_LT(mean_speed, 2.6);
        EXPECT_GT(max_rate, 1.0);
        EXPECT_LT(max_rate, 5.0);
      }
      EXPECT_LT(max_speed, style == MotionStyle::kHandheld ? 1.5 : 3.5);
    }
  }
}

// Clearance of a point from the corridor's walls (negative outside the corridor).
double corridor_clearance(const Eigen::Vector3d& p) {
  const double outer = std::min(kCorridorOuterHalfX - std::abs(p.x()),
                                kCorridorOuterHalfY - std::abs(p.y()));
  const double ix = kCorridorOuterHalfX - kCorridorWidth;
  const double iy = kCorridorOuterHalfY - kCorridorWidth;
  const Eigen::Vector2d outside_inner(std::max(std::abs(p.x()) - ix, 0.0),
                                      std::max(std::abs(p.y()) - iy, 0.0));
  const bool in_inner = std::abs(p.x()) < ix && std::abs(p.y()) < iy;
  return std::min(outer, in_inner ? -1.0 : outside_inner.norm());
}

TEST(TrajectoryTest, CorridorLoopGoesAroundAndReturnsToTheStart) {
  for (uint64_t seed = 0; seed < 4; ++seed) {
    const World world = make_corridor_loop_world(seed);
    for (MotionStyle style : {MotionStyle::kHandheld, MotionStyle::kAggressive}) {
      const double seconds = style == MotionStyle::kHandheld ? 90.0 : 40.0;
      const auto traj = make_corridor_loop_trajectory(style, seconds, seed);
      const Eigen::Vector3d start = traj->at(traj->start_ns()).T_w_b.translation();
      const Eigen::Vector3d end = traj->at(traj->end_ns()).T_w_b.translation();
      EXPECT_LT((start - end).norm(), 0.6) << "seed " << seed;
      bool east = false, west = false, north = false, south = false;
      double path = 0.0, min_clearance = 1e9;
      Eigen::Vector3d previous = start;
      for (int64_t t = 0; t <= traj->end_ns(); t += kSecond / 20) {
        const BodyState s = traj->at(t);
        const Eigen::Vector3d p = s.T_w_b.translation();
        const double clearance = corridor_clearance(p);
        min_clearance = std::min(min_clearance, clearance);
        EXPECT_GE(clearance, 0.8) << "seed " << seed << " t=" << t << " p=" << p.transpose();
        EXPECT_GE(p.z(), 1.2);
        EXPECT_LE(p.z(), 1.8);
        east |= p.x() > 13.0;
        west |= p.x() < -13.0;
        north |= p.y() > 4.0;
        south |= p.y() < -4.0;
        path += (p - previous).norm();
        previous = p;
        // Looking forward the first surface is not too close; the heading follows the corridor.
        RayHit hit;
        ASSERT_TRUE(world.intersect(p, s.T_w_b.rotation().col(0), &hit));
        EXPECT_GE(hit.distance, 0.8) << "seed " << seed << " t=" << t;
        if (s.v_w.norm() > 0.3) {
          const Eigen::Vector3d forward = s.T_w_b.rotation().col(0);
          EXPECT_GT(forward.dot(s.v_w.normalized()), std::cos(60.0 * M_PI / 180.0));
        }
      }
      EXPECT_TRUE(east && west && north && south);
      EXPECT_GT(min_clearance, 0.8);
      // One loop of the ~72 m centreline.
      EXPECT_GT(path, 66.0);
      EXPECT_LT(path, 85.0);
    }
  }
}

TEST(TrajectoryTest, DeterministicPerSeedAndDifferentAcrossSeeds) {
  const auto a = make_room_trajectory(MotionStyle::kHandheld, 20.0, 4);
  const auto b = make_room_trajectory(MotionStyle::kHandheld, 20.0, 4);
  const auto c = make_room_trajectory(MotionStyle::kHandheld, 20.0, 5);
  const BodyState sa = a->at(7 * kSecond), sb = b->at(7 * kSecond), sc = c->at(7 * kSecond);
  EXPECT_EQ(sa.T_w_b.translation(), sb.T_w_b.translation());
  EXPECT_EQ(sa.omega_b, sb.omega_b);
  EXPECT_GT((sa.T_w_b.translation() - sc.T_w_b.translation()).norm(), 1e-3);
  const auto d = make_corridor_loop_trajectory(MotionStyle::kAggressive, 40.0, 4);
  const auto e = make_corridor_loop_trajectory(MotionStyle::kAggressive, 40.0, 9);
  EXPECT_GT((d->at(3 * kSecond).omega_b - e->at(3 * kSecond).omega_b).norm(), 1e-3);
}

TEST(TrajectoryTest, RejectsBadDurations) {
  EXPECT_THROW(make_room_trajectory(MotionStyle::kHandheld, 0.0, 1), Error);
  EXPECT_THROW(make_room_trajectory(MotionStyle::kHandheld, NAN, 1), Error);
  EXPECT_THROW(make_corridor_loop_trajectory(MotionStyle::kAggressive, -3.0, 1), Error);
  EXPECT_THROW(make_corridor_loop_trajectory(MotionStyle::kHandheld, 0.5, 1), Error);
  const auto t = make_room_trajectory(MotionStyle::kHandheld, 12.5, 1, 1403636579763555584);
  EXPECT_EQ(t->end_ns() - t->start_ns(), 12500000000);
  EXPECT_DOUBLE_EQ(t->duration_s(), 12.5);
}

// TUM fr1/rpy-like: fast turns (peak ~100 deg/s) while the position stays within ~0.35 m.
TEST(TrajectoryTest, RoomRpyTurnsFastNearOnePoint) {
  for (uint64_t seed : {1ull, 2ull, 3ull}) {
    const auto traj = make_room_rpy_trajectory(20.0, seed);
    EXPECT_EQ(traj->at(kSecond / 4).omega_b.norm(), 0.0);  // static start
    const Eigen::Vector3d p0 = traj->at(0).T_w_b.translation();
    double max_rate = 0.0, max_offset = 0.0;
    for (int64_t t = 0; t <= traj->end_ns(); t += kSecond / 100) {
      const BodyState s = traj->at(t);
      max_rate = std::max(max_rate, s.omega_b.norm());
      max_offset = std::max(max_offset, (s.T_w_b.translation() - p0).norm());
      EXPECT_GT(s.T_w_b.translation().z(), 1.3);
      EXPECT_LT(s.T_w_b.translation().z(), 1.8);
    }
    const double deg = 180.0 / M_PI;
    EXPECT_GT(max_rate * deg, 70.0) << seed;
    EXPECT_LT(max_rate * deg, 130.0) << seed;
    EXPECT_LT(max_offset, 0.7) << seed;
  }
}

// Driving: 10-13 m/s along the street centreline, turning up to a few deg per 10 Hz frame,
// facing along the road and well inside the facades.
TEST(TrajectoryTest, StreetDrivesAlongTheRoadTurningAFewDegreesPerFrame) {
  const auto traj = make_street_trajectory(30.0, 1);
  double max_turn_deg = 0.0, min_speed = 1e9, max_speed = 0.0;
  for (int64_t t = 0; t + kSecond / 10 <= traj->end_ns(); t += kSecond / 10) {
    const BodyState s = traj->at(t), next = traj->at(t + kSecond / 10);
    const Eigen::Vector3d p = s.T_w_b.translation();
    const double road_y = kStreetAmplitude * std::sin(2.0 * M_PI * p.x() / kStreetWavelength);
    EXPECT_LT(std::abs(p.y() - road_y), 0.5) << t;
    EXPECT_NEAR(p.z(), 1.65, 0.05);
    const Eigen::Vector3d forward = s.T_w_b.rotation().col(0);
    EXPECT_GT(forward.dot(s.v_w.normalized()), std::cos(2.0 * M_PI / 180.0)) << t;
    min_speed = std::min(min_speed, s.v_w.norm());
    max_speed = std::max(max_speed, s.v_w.norm());
    const Eigen::Matrix3d dR = s.T_w_b.rotation().transpose() * next.T_w_b.rotation();
    max_turn_deg = std::max(max_turn_deg, so3_log(dR).norm() * 180.0 / M_PI);
  }
  EXPECT_GT(min_speed, 9.9);
  EXPECT_LT(max_speed, 13.5);
  EXPECT_GT(max_turn_deg, 1.8);
  EXPECT_LT(max_turn_deg, 3.0);
  // The world's facades face the road and the trajectory stays > 8 m from them.
  const World world = make_street_world(1, 400.0);
  int facades = 0;
  for (const TexturedQuad& q : world.quads) {
    if (q.kind != QuadKind::kWall) continue;
    ++facades;
    const double x = q.origin.x() + 0.5 * q.size_u * q.axis_u.x();
    const double road_y = kStreetAmplitude * std::sin(2.0 * M_PI * x / kStreetWavelength);
    const Eigen::Vector3d centre = q.point_at(0.5 * q.size_u, 0.0);
    EXPECT_GT(q.normal().dot(Eigen::Vector3d(x, road_y, 0.0) - centre), 0.0);
  }
  EXPECT_GT(facades, 200);
  for (int64_t t = 0; t <= traj->end_ns(); t += kSecond / 2) {
    const Eigen::Vector3d p = traj->at(t).T_w_b.translation();
    RayHit hit;
    for (const Eigen::Vector3d& dir : {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, -1, 0)}) {
      ASSERT_TRUE(world.intersect(Eigen::Vector3d(p.x(), p.y(), 3.0), dir, &hit)) << t;  // above the boxes
      EXPECT_GT(hit.distance, 8.0) << t;
    }
  }
}

}  // namespace
}  // namespace geoflow
