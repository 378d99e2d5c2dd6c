// Synthetic worlds made of textured rectangles (a room, a corridor loop) and ray casting
// against them: the geometry that the renderer, the feature simulator and the tests share.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace geoflow {

// What a quad belongs to; lets presets pick e.g. all walls to make them low-texture.
enum class QuadKind { kFloor, kCeiling, kWall, kBox };

// A rectangle origin + s*axis_u + t*axis_v, s in [0, size_u], t in [0, size_v] (metres).
// axis_u, axis_v are unit and orthogonal; normal = axis_u x axis_v points into the free space.
struct TexturedQuad {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_u = Eigen::Vector3d::UnitX();
  Eigen::Vector3d axis_v = Eigen::Vector3d::UnitY();
  double size_u = 1.0;
  double size_v = 1.0;
  uint64_t texture_seed = 0;
  bool low_texture = false;
  QuadKind kind = QuadKind::kWall;

  Eigen::Vector3d normal() const { return axis_u.cross(axis_v); }
  double area() const { return size_u * size_v; }
  Eigen::Vector3d point_at(double s, double t) const { return origin + s * axis_u + t * axis_v; }
};

struct RayHit {
  double distance = 0.0;          // metres along the ray from origin_w
  int quad_index = -1;
  Eigen::Vector2d surface_st = Eigen::Vector2d::Zero();  // (s, t) in metres on the quad
  Eigen::Vector3d point_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_w = Eigen::Vector3d::Zero();    // the quad's normal (not flipped)
  bool front_face = true;  // the ray arrived from the side the normal points to
};

class World {
 public:
  std::vector<TexturedQuad> quads;

  // Nearest hit of the ray origin_w + d * dir_w (d in (0, max_distance], metres; dir_w need not
  // be unit) with any quad, front or back face. Returns false (hit untouched) when none.
  bool intersect(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& dir_w, RayHit* hit,
                 double max_distance = 1e9) const;
};

// A rectangle with unit, orthogonal axes; throws geoflow::Error on degenerate input.
TexturedQuad make_quad(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis_u,
                       const Eigen::Vector3d& axis_v, double size_u, double size_v,
                       uint64_t texture_seed, QuadKind kind = QuadKind::kWall);

// Appends an axis-aligned box standing on z = min_corner.z(): 4 sides + top (5 quads), normals
// outward. Texture seeds are texture_seed_base + 0..4.
void add_box(World* world, const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner,
             uint64_t texture_seed_base, QuadKind kind = QuadKind::kBox);

// A closed room 8 x 6 x 3 m (x in [-4, 4], y in [-3, 3], z in [0, 3]) with a seed-dependent set
// of boxes along the walls (at most 0.8 m from a wall, at most 1.0 m high), so the space at least
// 1 m from every wall and above 1.1 m is free for the camera trajectory.
World make_room_world(uint64_t seed);

// Room extent used by make_room_world and the room trajectories.
constexpr double kRoomHalfX = 4.0;
constexpr double kRoomHalfY = 3.0;
constexpr double kRoomHeight = 3.0;

// A rectangular corridor loop: outer 30 x 12 m (x in [-15, 15], y in [-6, 6]), corridor 2.5 m
// wide and 3 m high; walls, floor and ceiling are split into pieces of at most 7.5 m with their
// own textures; a few low boxes (at most 0.5 m deep, 1.0 m high) stand against the walls of the
// straight parts. The corridor centreline is the rectangle |x| = 13.75, |y| = 4.75.
World make_corridor_loop_world(uint64_t seed);

constexpr double kCorridorOuterHalfX = 15.0;
constexpr double kCorridorOuterHalfY = 6.0;
constexpr double kCorridorWidth = 2.5;
constexpr double kCorridorHeight = 3.0;

// A winding street for driving sequences: the road centreline y = kStreetAmplitude *
// sin(2 pi x / kStreetWavelength) on the ground z = 0 for x in [-30, length_m]; building
// facades (vertical quads of 6 m or less along the curve, 6-16 m high, seed-dependent) at
// kStreetHalfWidth either side of it, facing the road; the ground as 20 x 20 m tiles over the
// street's bounding box; a few 2 x 2 m boxes (parked vans, kiosks; at most 2.2 m high) with
// their centres 6.5 m from the centreline. Curvature is at most A (2 pi / L)^2 = 0.044 / m
// (a 23 m radius), so the facades on the inside of a bend stay clear of each other.
World make_street_world(uint64_t seed, double length_m);

constexpr double kStreetAmplitude = 16.0;
constexpr double kStreetWavelength = 120.0;
constexpr double kStreetHalfWidth = 9.0;

// A point on a world surface and the quad it lies on.
struct SurfacePoint {
  Eigen::Vector3d point_w;
  int quad_index;
};

// `count` points uniform by area over all quads, deterministic for a seed.
std::vector<SurfacePoint> sample_surface(const World& world, int count, uint64_t seed);
std::vector<Eigen::Vector3d> sample_surface_points(const World& world, int count, uint64_t seed);

// Axis-aligned bounds of all quad corners (empty box for an empty world).
Eigen::AlignedBox3d world_bounds(const World& world);

// Marks the given quads low-texture (throws geoflow::Error on an index out of range).
void mark_low_texture(World* world, const std::vector<int>& quad_indices);
// Indices of all quads of one kind, in order.
std::vector<int> quads_of_kind(const World& world, QuadKind kind);

}  // namespace geoflow
