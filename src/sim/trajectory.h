// Smooth 6-DoF ground-truth body trajectories with analytic velocity, acceleration, angular
// velocity and angular acceleration, for the IMU simulator, the renderer and the tests.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "geometry/se3.h"

namespace geoflow {

// Body frame: x forward, y left, z up. All derivatives are exact (analytic), not differenced.
struct BodyState {
  int64_t t_ns = 0;
  SE3 T_w_b;
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();      // d p_w / dt
  Eigen::Vector3d a_w = Eigen::Vector3d::Zero();      // d v_w / dt (no gravity in it)
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();  // body angular velocity: dR/dt = R [omega_b]x
  Eigen::Vector3d alpha_b = Eigen::Vector3d::Zero();  // d omega_b / dt
};

enum class MotionStyle { kHandheld, kAggressive };

// A trajectory defined for every t (the designed motion lies in [start_ns, end_ns]).
class SimTrajectory {
 public:
  virtual ~SimTrajectory() = default;
  virtual BodyState at(int64_t t_ns) const = 0;
  virtual int64_t start_ns() const = 0;
  virtual int64_t end_ns() const = 0;
  double duration_s() const { return 1e-9 * static_cast<double>(end_ns() - start_ns()); }
};

// Handheld: walking speed (~0.5-1 m/s), gentle rotations, and exactly static for the first
// kHandheldStaticSeconds (zero velocity and angular velocity), then blended into motion so that
// position is C3 and rotation C3 (no IMU jumps). Aggressive: ~2 m/s, larger and faster
// rotations, moving from the first instant.
constexpr double kHandheldStaticSeconds = 1.0;
// Duration of the blend from rest to full motion after the static start.
constexpr double kHandheldBlendSeconds = 2.0;

// Inside make_room_world's room: the body stays at least 1 m from every wall and between 1.2 m
// and 1.9 m high; it loops around the room looking roughly along its direction of travel.
// Throws geoflow::Error for seconds <= 0.
std::unique_ptr<SimTrajectory> make_room_trajectory(MotionStyle style, double seconds,
                                                    uint64_t seed, int64_t start_ns = 0);

// Along make_corridor_loop_world's corridor centreline (smooth corners), looking along the
// corridor: one full loop in `lap_seconds` (<= 0: in `seconds`, ending where it started, up to
// the handheld wobble), then on into the next lap until `seconds`.
std::unique_ptr<SimTrajectory> make_corridor_loop_trajectory(MotionStyle style, double seconds,
                                                             uint64_t seed, int64_t start_ns = 0,
                                                             double lap_seconds = 0.0);

// TUM fr1/rpy-like: the body stays within ~0.35 m of a point near the room centre (1.35-1.75 m
// high) and turns fast about all three axes: yaw, pitch and roll wobbles of up to 30, 15 and
// 15 deg with peak rates of about 80, 45 and 45 deg/s (about 100 deg/s together) on a slow yaw
// sweep of ~15 deg/s round the room. Static for the first 0.5 s, then blended into motion over 1 s.
std::unique_ptr<SimTrajectory> make_room_rpy_trajectory(double seconds, uint64_t seed, int64_t start_ns = 0);

// Driving (KITTI-like) along make_street_world's centreline from x = 0 at `speed_mps` along x
// (10-13 m/s along the road for 10 m/s, turning up to ~25 deg/s in the bends), 1.65 m above the
// road, facing along it, with a lane wobble of up to 0.4 m and suspension pitch and roll of up to
// 0.6 deg. Moving from the first instant. Covers about 1.15 * speed_mps * seconds of road.
std::unique_ptr<SimTrajectory> make_street_trajectory(double seconds, uint64_t seed, int64_t start_ns = 0,
                                                      double speed_mps = 10.0);

}  // namespace geoflow
