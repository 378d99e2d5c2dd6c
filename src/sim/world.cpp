#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "common/error.h"
#include "sim/sim_random.h"

namespace geoflow {
namespace {

// Hits closer than this to the ray origin are ignored, so a ray leaving a surface point does
// not hit its own quad.
constexpr double kMinHitDistance = 1e-9;

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Vertical wall pieces from a to b (horizontal points at height z0), normal = u x z: the
// right-hand side of the direction a -> b seen from above.
void add_wall_pieces(World* world, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double z0,
                     double height, double max_piece, QuadKind kind) {
  const Eigen::Vector2d ab = b - a;
  const double length = ab.norm();
  const int pieces = std::max(1, static_cast<int>(std::ceil(length / max_piece - 1e-9)));
  const Eigen::Vector3d u(ab.x() / length, ab.y() / length, 0.0);
  const double piece = length / pieces;
  for (int i = 0; i < pieces; ++i) {
    const Eigen::Vector2d start = a + (ab / length) * (piece * i);
    world->quads.push_back(make_quad(Eigen::Vector3d(start.x(), start.y(), z0), u,
                                     Eigen::Vector3d::UnitZ(), piece, height, 0, kind));
  }
}

// Horizontal rectangle [x0, x1] x [y0, y1] at height z split into pieces of at most max_piece
// along its longer side; facing up (floor) or down (ceiling).
void add_horizontal_pieces(World* world, double x0, double x1, double y0, double y1, double z,
                           bool facing_up, double max_piece, QuadKind kind) {
  const bool along_x = (x1 - x0) >= (y1 - y0);
  const double length = along_x ? x1 - x0 : y1 - y0;
  const int pieces = std::max(1, static_cast<int>(std::ceil(length / max_piece - 1e-9)));
  const double piece = length / pieces;
  for (int i = 0; i < pieces; ++i) {
    double px0 = x0, px1 = x1, py0 = y0, py1 = y1;
    if (along_x) {
      px0 = x0 + piece * i;
      px1 = px0 + piece;
    } else {
      py0 = y0 + piece * i;
      py1 = py0 + piece;
    }
    if (facing_up) {
      world->quads.push_back(make_quad(Eigen::Vector3d(px0, py0, z), Eigen::Vector3d::UnitX(),
                                       Eigen::Vector3d::UnitY(), px1 - px0, py1 - py0, 0, kind));
    } else {
      world->quads.push_back(make_quad(Eigen::Vector3d(px0, py0, z), Eigen::Vector3d::UnitY(),
                                       Eigen::Vector3d::UnitX(), py1 - py0, px1 - px0, 0, kind));
    }
  }
}

// Distinct texture seeds for every quad, derived from the world seed.
void assign_texture_seeds(World* world, uint64_t seed) {
  const uint64_t base = derive_seed(seed, 0x7E47u);
  for (std::size_t i = 0; i < world->quads.size(); ++i) {
    world->quads[i].texture_seed = derive_seed(base, i);
  }
}

struct Footprint {
  double x0, x1, y0, y1;
  bool overlaps(const Footprint& o, double margin) const {
    return x0 < o.x1 + margin && o.x0 < x1 + margin && y0 < o.y1 + margin && o.y0 < y1 + margin;
  }
};

// A box footprint against one wall of the rectangle [-hx, hx] x [-hy, hy] seen from inside
// (wall 0: y = -hy, 1: x = +hx, 2: y = +hy, 3: x = -hx), `position` along the wall.
Footprint footprint_against_wall(int wall, double hx, double hy, double position, double length,
                                 double gap, double depth) {
  switch (wall) {
    case 0: return {position, position + length, -hy + gap, -hy + gap + depth};
    case 1: return {hx - gap - depth, hx - gap, position, position + length};
    case 2: return {position, position + length, hy - gap - depth, hy - gap};
    default: return {-hx + gap, -hx + gap + depth, position, position + length};
  }
}

}  // namespace

bool World::intersect(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& dir_w, RayHit* hit,
                      double max_distance) const {
  const double length = dir_w.norm();
  if (!(length > 0.0) || !std::isfinite(length) || !finite(origin_w)) return false;
  const Eigen::Vector3d d = dir_w / length;
  double best = max_distance;
  int best_index = -1;
  double best_s = 0.0, best_t = 0.0, best_denom = 0.0;
  const int n = static_cast<int>(quads.size());
  for (int i = 0; i < n; ++i) {
    const TexturedQuad& q = quads[i];
    const Eigen::Vector3d normal = q.axis_u.cross(q.axis_v);
    const double denom = normal.dot(d);
    if (std::abs(denom) < 1e-14) continue;  // parallel to the plane
    const Eigen::Vector3d rel = q.origin - origin_w;
    const double distance = normal.dot(rel) / denom;
    // Early out by distance before the in-rectangle test.
    if (!(distance > kMinHitDistance) || distance >= best) continue;
    const Eigen::Vector3d local = distance * d - rel;
    const double s = local.dot(q.axis_u);
    if (s < 0.0 || s > q.size_u) continue;
    const double t = local.dot(q.axis_v);
    if (t < 0.0 || t > q.size_v) continue;
    best = distance;
    best_index = i;
    best_s = s;
    best_t = t;
    best_denom = denom;
  }
  if (best_index < 0) return false;
  if (hit != nullptr) {
    const TexturedQuad& q = quads[best_index];
    hit->distance = best;
    hit->quad_index = best_index;
    hit->surface_st = Eigen::Vector2d(best_s, best_t);
    hit->point_w = q.point_at(best_s, best_t);
    hit->normal_w = q.normal();
    hit->front_face = best_denom < 0.0;
  }
  return true;
}

TexturedQuad make_quad(const Eigen::Vector3d& origin, const Eigen::Vector3d& axis_u,
                       const Eigen::Vector3d& axis_v, double size_u, double size_v,
                       uint64_t texture_seed, QuadKind kind) {
  if (!finite(origin) || !finite(axis_u) || !finite(axis_v) || !std::isfinite(size_u) ||
      !std::isfinite(size_v)) {
    throw Error("make_quad: non-finite origin, axes or sizes");
  }
  if (std::abs(axis_u.norm() - 1.0) > 1e-9 || std::abs(axis_v.norm() - 1.0) > 1e-9 ||
      std::abs(axis_u.dot(axis_v)) > 1e-9) {
    throw Error("make_quad: axis_u and axis_v must be unit and orthogonal");
  }
  if (!(size_u > 0.0) || !(size_v > 0.0)) {
    throw Error("make_quad: sizes must be positive, got " + std::to_string(size_u) + " x " +
                std::to_string(size_v));
  }
  TexturedQuad q;
  q.origin = origin;
  q.axis_u = axis_u;
  q.axis_v = axis_v;
  q.size_u = size_u;
  q.size_v = size_v;
  q.texture_seed = texture_seed;
  q.low_texture = false;
  q.kind = kind;
  return q;
}

void add_box(World* world, const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner,
             uint64_t texture_seed_base, QuadKind kind) {
  if (world == nullptr) throw Error("add_box: null world");
  const Eigen::Vector3d size = max_corner - min_corner;
  if (!finite(min_corner) || !finite(max_corner) || !(size.minCoeff() > 0.0)) {
    throw Error("add_box: max_corner must exceed min_corner in every coordinate");
  }
  const double x0 = min_corner.x(), y0 = min_corner.y(), x1 = max_corner.x(), y1 = max_corner.y();
  const double z0 = min_corner.z(), h = size.z();
  // Counter-clockwise seen from above, so u x z points out of the box.
  const Eigen::Vector2d corners[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  const std::size_t first = world->quads.size();
  for (int i = 0; i < 4; ++i) {
    add_wall_pieces(world, corners[i], corners[(i + 1) % 4], z0, h, 1e9, kind);
  }
  world->quads.push_back(make_quad(Eigen::Vector3d(x0, y0, max_corner.z()),
                                   Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), size.x(),
                                   size.y(), 0, kind));
  for (std::size_t i = first; i < world->quads.size(); ++i) {
    world->quads[i].texture_seed = texture_seed_base + (i - first);
  }
}

World make_room_world(uint64_t seed) {
  World world;
  const double hx = kRoomHalfX, hy = kRoomHalfY, h = kRoomHeight;
  add_horizontal_pieces(&world, -hx, hx, -hy, hy, 0.0, true, 1e9, QuadKind::kFloor);
  add_horizontal_pieces(&world, -hx, hx, -hy, hy, h, false, 1e9, QuadKind::kCeiling);
  // Clockwise seen from above: the walls face inwards.
  const Eigen::Vector2d corners[4] = {{-hx, -hy}, {-hx, hy}, {hx, hy}, {hx, -hy}};
  for (int i = 0; i < 4; ++i) {
    add_wall_pieces(&world, corners[i], corners[(i + 1) % 4], 0.0, h, 1e9, QuadKind::kWall);
  }

  std::mt19937_64 rng(derive_seed(seed, 0xB0Cu));
  const int wanted = 4 + static_cast<int>(uniform_index(rng, 4));  // 4..7 boxes
  std::vector<Footprint> placed;
  for (int attempt = 0; attempt < 200 && static_cast<int>(placed.size()) < wanted; ++attempt) {
    const int wall = static_cast<int>(uniform_index(rng, 4));
    const double length = uniform(rng, 0.4, 1.2);
    const double gap = uniform(rng, 0.02, 0.1);
    const double depth = uniform(rng, 0.3, 0.7);
    const double height = uniform(rng, 0.3, 1.0);
    const double along = (wall % 2 == 0) ? hx : hy;
    const double position = uniform(rng, -along + 0.1, along - 0.1 - length);
    const Footprint f = footprint_against_wall(wall, hx, hy, position, length, gap, depth);
    bool clear = true;
    for (const Footprint& other : placed) clear = clear && !f.overlaps(other, 0.1);
    if (!clear) continue;
    placed.push_back(f);
    add_box(&world, Eigen::Vector3d(f.x0, f.y0, 0.0), Eigen::Vector3d(f.x1, f.y1, height), 0);
  }
  assign_texture_seeds(&world, seed);
  return world;
}

World make_corridor_loop_world(uint64_t seed) {
  World world;
  const double ox = kCorridorOuterHalfX, oy = kCorridorOuterHalfY, w = kCorridorWidth;
  const double ix = ox - w, iy = oy - w, h = kCorridorHeight;
  const double piece = 7.5;
  // Floor and ceiling of the ring: two long strips (north, south) and two short ones.
  for (int ceiling = 0; ceiling < 2; ++ceiling) {
    const double z = ceiling ? h : 0.0;
    const QuadKind kind = ceiling ? QuadKind::kCeiling : QuadKind::kFloor;
    add_horizontal_pieces(&world, -ox, ox, iy, oy, z, !ceiling, piece, kind);
    add_horizontal_pieces(&world, -ox, ox, -oy, -iy, z, !ceiling, piece, kind);
    add_horizontal_pieces(&world, ix, ox, -iy, iy, z, !ceiling, piece, kind);
    add_horizontal_pieces(&world, -ox, -ix, -iy, iy, z, !ceiling, piece, kind);
  }
  // Outer walls clockwise (facing in), inner walls counter-clockwise (facing out).
  const Eigen::Vector2d outer[4] = {{-ox, -oy}, {-ox, oy}, {ox, oy}, {ox, -oy}};
  const Eigen::Vector2d inner[4] = {{-ix, -iy}, {ix, -iy}, {ix, iy}, {-ix, iy}};
  for (int i = 0; i < 4; ++i) {
    add_wall_pieces(&world, outer[i], outer[(i + 1) % 4], 0.0, h, piece, QuadKind::kWall);
    add_wall_pieces(&world, inner[i], inner[(i + 1) % 4], 0.0, h, piece, QuadKind::kWall);
  }

  // Low boxes against the long walls' straight parts (away from the corner squares).
  std::mt19937_64 rng(derive_seed(seed, 0xC0Bu));
  const int wanted = 3 + static_cast<int>(uniform_index(rng, 3));  // 3..5
  std::vector<Footprint> placed;
  for (int attempt = 0; attempt < 200 && static_cast<int>(placed.size()) < wanted; ++attempt) {
    const bool north = uniform01(rng) < 0.5;
    const bool against_outer = uniform01(rng) < 0.5;
    const double length = uniform(rng, 0.5, 1.5);
    const double gap = uniform(rng, 0.02, 0.08);
    const double depth = uniform(rng, 0.25, 0.42);
    const double height = uniform(rng, 0.4, 1.0);
    const double x0 = uniform(rng, -ix + 0.5, ix - 0.5 - length);
    double y0, y1;
    if (north == against_outer) {  // box stands on the wall with the larger y
      y1 = (north ? oy : -iy) - gap;
      y0 = y1 - depth;
    } else {
      y0 = (north ? iy : -oy) + gap;
      y1 = y0 + depth;
    }
    const Footprint f{x0, x0 + length, y0, y1};
    bool clear = true;
    for (const Footprint& other : placed) clear = clear && !f.overlaps(other, 0.3);
    if (!clear) continue;
    placed.push_back(f);
    add_box(&world, Eigen::Vector3d(f.x0, f.y0, 0.0), Eigen::Vector3d(f.x1, f.y1, height), 0);
  }
  assign_texture_seeds(&world, seed);
  return world;
}

World make_street_world(uint64_t seed, double length_m) {
  if (!(length_m > 0.0) || !(length_m < 1e5)) throw Error("make_street_world: length must be in (0, 1e5) m");
  World world;
  std::mt19937_64 rng(derive_seed(seed, 0x57EEu));
  const double k = 2.0 * M_PI / kStreetWavelength;
  const double x_begin = -30.0, x_end = length_m;
  auto centre = [&](double x) -> Eigen::Vector2d { return Eigen::Vector2d(x, kStreetAmplitude * std::sin(k * x)); };
  auto left_normal = [&](double x) -> Eigen::Vector2d {  // unit normal to the left of the direction of travel
    const Eigen::Vector2d d(1.0, kStreetAmplitude * k * std::cos(k * x));
    return Eigen::Vector2d(-d.y(), d.x()) / d.norm();
  };
  // Facade points: offset curves sampled finely enough that no piece exceeds 6 m.
  const int steps = static_cast<int>(std::ceil((x_end - x_begin) / 3.0));
  std::vector<Eigen::Vector2d> left, right;
  for (int i = 0; i <= steps; ++i) {
    const double x = x_begin + (x_end - x_begin) * i / steps;
    left.push_back(centre(x) + kStreetHalfWidth * left_normal(x));
    right.push_back(centre(x) - kStreetHalfWidth * left_normal(x));
  }
  // Buildings: runs of 2-4 pieces share one height.
  auto add_facade = [&](const std::vector<Eigen::Vector2d>& pts, bool is_left) {
    double height = 0.0;
    int run = 0;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      if (run-- <= 0) {
        height = uniform(rng, 6.0, 16.0);
        run = 1 + static_cast<int>(uniform_index(rng, 3));
      }
      // Left facade runs with the road (normal u x z points right, to the road); right against.
      const Eigen::Vector2d a = is_left ? pts[i] : pts[i + 1], b = is_left ? pts[i + 1] : pts[i];
      add_wall_pieces(&world, a, b, 0.0, height, 1e9, QuadKind::kWall);
    }
  };
  add_facade(left, true);
  add_facade(right, false);
  // Ground tiles over the bounding box of the facades.
  double y_min = 0.0, y_max = 0.0;
  for (const auto* pts : {&left, &right}) {
    for (const Eigen::Vector2d& p : *pts) {
      y_min = std::min(y_min, p.y());
      y_max = std::max(y_max, p.y());
    }
  }
  const double tile = 20.0;
  for (double x0 = x_begin; x0 < x_end; x0 += tile) {
    for (double y0 = y_min; y0 < y_max; y0 += tile) {
      world.quads.push_back(make_quad(Eigen::Vector3d(x0, y0, 0.0), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                      std::min(tile, x_end - x0), std::min(tile, y_max - y0), 0, QuadKind::kFloor));
    }
  }
  // Boxes by the kerb, alternating sides, every 18-30 m.
  bool on_left = uniform01(rng) < 0.5;
  for (double x = x_begin + uniform(rng, 5.0, 15.0); x < x_end - 2.0; x += uniform(rng, 18.0, 30.0)) {
    const Eigen::Vector2d c = centre(x) + (on_left ? 6.5 : -6.5) * left_normal(x);
    const double height = uniform(rng, 1.2, 2.2);
    add_box(&world, Eigen::Vector3d(c.x() - 1.0, c.y() - 1.0, 0.0), Eigen::Vector3d(c.x() + 1.0, c.y() + 1.0, height),
            0);
    on_left = !on_left;
  }
  assign_texture_seeds(&world, seed);
  return world;
}

std::vector<SurfacePoint> sample_surface(const World& world, int count, uint64_t seed) {
  if (count < 0) throw Error("sample_surface: negative count " + std::to_string(count));
  std::vector<SurfacePoint> points;
  if (count == 0) return points;
  if (world.quads.empty()) throw Error("sample_surface: the world has no quads");
  std::vector<double> cumulative(world.quads.size());
  double total = 0.0;
  for (std::size_t i = 0; i < world.quads.size(); ++i) {
    total += world.quads[i].area();
    cumulative[i] = total;
  }
  std::mt19937_64 rng(seed);
  points.reserve(count);
  for (int k = 0; k < count; ++k) {
    const double pick = uniform01(rng) * total;
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    const int index = static_cast<int>(
        std::min<std::ptrdiff_t>(it - cumulative.begin(), cumulative.size() - 1));
    const TexturedQuad& q = world.quads[index];
    const double s = uniform01(rng) * q.size_u;
    const double t = uniform01(rng) * q.size_v;
    points.push_back({q.point_at(s, t), index});
  }
  return points;
}

std::vector<Eigen::Vector3d> sample_surface_points(const World& world, int count, uint64_t seed) {
  std::vector<Eigen::Vector3d> points;
  for (const SurfacePoint& p : sample_surface(world, count, seed)) points.push_back(p.point_w);
  return points;
}

Eigen::AlignedBox3d world_bounds(const World& world) {
  Eigen::AlignedBox3d box;  // empty
  for (const TexturedQuad& q : world.quads) {
    box.extend(q.origin);
    box.extend(q.point_at(q.size_u, 0.0));
    box.extend(q.point_at(0.0, q.size_v));
    box.extend(q.point_at(q.size_u, q.size_v));
  }
  return box;
}

void mark_low_texture(World* world, const std::vector<int>& quad_indices) {
  if (world == nullptr) throw Error("mark_low_texture: null world");
  for (int index : quad_indices) {
    if (index < 0 || index >= static_cast<int>(world->quads.size())) {
      throw Error("mark_low_texture: quad index " + std::to_string(index) +
                  " out of range (world has " + std::to_string(world->quads.size()) + " quads)");
    }
  }
  for (int index : quad_indices) world->quads[index].low_texture = true;
}

std::vector<int> quads_of_kind(const World& world, QuadKind kind) {
  std::vector<int> indices;
  for (std::size_t i = 0; i < world.quads.size(); ++i) {
    if (world.quads[i].kind == kind) indices.push_back(static_cast<int>(i));
  }
  return indices;
}

}  // namespace geoflow
