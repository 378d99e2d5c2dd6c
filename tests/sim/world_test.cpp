#include "sim/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "common/error.h"

namespace geoflow {
namespace {

World unit_square_world() {
  World w;
  // Square [0,2] x [0,1] in the plane z = 1, normal -z (facing a camera below it).
  w.quads.push_back(make_quad(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::UnitY(),
                              Eigen::Vector3d::UnitX(), 1.0, 2.0, 7));
  return w;
}

TEST(WorldTest, RayQuadKnownAnswer) {
  const World w = unit_square_world();
  RayHit hit;
  // From (0.5, 0.25, 0) towards (1.5, 0.75, 1): hits at that point, distance |(1, 0.5, 1)| = 1.5.
  const Eigen::Vector3d o(0.5, 0.25, 0.0);
  const Eigen::Vector3d target(1.5, 0.75, 1.0);
  ASSERT_TRUE(w.intersect(o, (target - o) * 3.0, &hit));  // non-unit direction
  EXPECT_NEAR(hit.distance, 1.5, 1e-12);
  EXPECT_EQ(hit.quad_index, 0);
  EXPECT_NEAR((hit.point_w - target).norm(), 0.0, 1e-12);
  // s along axis_u = y, t along axis_v = x.
  EXPECT_NEAR(hit.surface_st.x(), 0.75, 1e-12);
  EXPECT_NEAR(hit.surface_st.y(), 1.5, 1e-12);
  EXPECT_NEAR((hit.normal_w - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
  EXPECT_TRUE(hit.front_face);

  // From above: back face, still a hit.
  ASSERT_TRUE(w.intersect(Eigen::Vector3d(1, 0.5, 3), Eigen::Vector3d(0, 0, -1), &hit));
  EXPECT_NEAR(hit.distance, 2.0, 1e-12);
  EXPECT_FALSE(hit.front_face);
}

TEST(WorldTest, RayMissesOutsideBehindParallelAndBeyondMax) {
  const World w = unit_square_world();
  RayHit hit;
  hit.quad_index = 42;
  EXPECT_FALSE(w.intersect(Eigen::Vector3d(2.5, 0.5, 0), Eigen::Vector3d(0, 0, 1), &hit));
  EXPECT_FALSE(w.intersect(Eigen::Vector3d(1, 0.5, 0), Eigen::Vector3d(0, 0, -1), &hit));
  EXPECT_FALSE(w.intersect(Eigen::Vector3d(1, 0.5, 0), Eigen::Vector3d(1, 0, 0), &hit));
  EXPECT_FALSE(w.intersect(Eigen::Vector3d(1, 0.5, 0), Eigen::Vector3d(0, 0, 1), &hit, 0.999));
  EXPECT_FALSE(w.intersect(Eigen::Vector3d(1, 0.5, 0), Eigen::Vector3d::Zero(), &hit));
  EXPECT_EQ(hit.quad_index, 42);  // untouched on a miss
  EXPECT_TRUE(w.intersect(Eigen::Vector3d(1, 0.5, 0), Eigen::Vector3d(0, 0, 1), &hit, 1.001));
  // Edges are inclusive.
  EXPECT_TRUE(w.intersect(Eigen::Vector3d(2, 1, 0), Eigen::Vector3d(0, 0, 1), &hit));
}

TEST(WorldTest, NearestOfSeveralQuads) {
  World w;
  for (int i = 0; i < 5; ++i) {
    w.quads.push_back(make_quad(Eigen::Vector3d(-1, -1, 5.0 - i), Eigen::Vector3d::UnitX(),
                                Eigen::Vector3d::UnitY(), 2.0, 2.0, i));
  }
  RayHit hit;
  ASSERT_TRUE(w.intersect(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), &hit));
  EXPECT_EQ(hit.quad_index, 4);
  EXPECT_NEAR(hit.distance, 1.0, 1e-12);
  ASSERT_TRUE(w.intersect(Eigen::Vector3d(0, 0, 2.5), Eigen::Vector3d(0, 0, 1), &hit));
  EXPECT_EQ(hit.quad_index, 2);
  EXPECT_NEAR(hit.distance, 0.5, 1e-12);
  ASSERT_TRUE(w.intersect(Eigen::Vector3d(0, 0, 2.5), Eigen::Vector3d(0, 0, -1), &hit));
  EXPECT_EQ(hit.quad_index, 3);
}

TEST(WorldTest, MakeQuadRejectsBadAxes) {
  EXPECT_THROW(make_quad(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 1, 0),
                         Eigen::Vector3d::UnitZ(), 1, 1, 0),
               Error);
  EXPECT_THROW(make_quad(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(),
                         Eigen::Vector3d::UnitX(), 1, 1, 0),
               Error);
  EXPECT_THROW(make_quad(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(),
                         Eigen::Vector3d::UnitY(), 0.0, 1, 0),
               Error);
  EXPECT_THROW(make_quad(Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d::UnitX(),
                         Eigen::Vector3d::UnitY(), 1, 1, 0),
               Error);
}

TEST(WorldTest, BoxFacesPointOutward) {
  World w;
  add_box(&w, Eigen::Vector3d(1, 2, 0), Eigen::Vector3d(2, 4, 1.5), 100);
  ASSERT_EQ(w.quads.size(), 5u);
  const Eigen::Vector3d centre(1.5, 3.0, 0.75);
  double area = 0.0;
  for (std::size_t i = 0; i < w.quads.size(); ++i) {
    const TexturedQuad& q = w.quads[i];
    const Eigen::Vector3d face_centre = q.point_at(0.5 * q.size_u, 0.5 * q.size_v);
    EXPECT_GT(q.normal().dot(face_centre - centre), 0.0) << "face " << i;
    EXPECT_EQ(q.texture_seed, 100u + i);
    EXPECT_EQ(q.kind, QuadKind::kBox);
    area += q.area();
  }
  EXPECT_NEAR(area, 2 * (1 * 1.5) + 2 * (2 * 1.5) + 1 * 2, 1e-12);
  // A ray from outside hits the near side first, at the expected distance.
  RayHit hit;
  ASSERT_TRUE(w.intersect(Eigen::Vector3d(0, 3, 0.5), Eigen::Vector3d(1, 0, 0), &hit));
  EXPECT_NEAR(hit.distance, 1.0, 1e-12);
  EXPECT_TRUE(hit.front_face);
  EXPECT_THROW(add_box(&w, Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 2, 2), 0), Error);
}

// Every ray from a point inside a closed world hits a front face, never escapes.
void expect_closed_from(const World& w, const Eigen::Vector3d& inside) {
  int n = 0;
  for (int i = 0; i < 24; ++i) {
    for (int j = 0; j < 12; ++j) {
      const double az = 2 * M_PI * (i + 0.37) / 24, el = M_PI * ((j + 0.5) / 12 - 0.5);
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                              std::sin(el));
      RayHit hit;
      ASSERT_TRUE(w.intersect(inside, d, &hit)) << "ray " << d.transpose() << " escaped";
      EXPECT_TRUE(hit.front_face) << "hit the back of quad " << hit.quad_index;
      EXPECT_GT(hit.distance, 0.0);
      ++n;
    }
  }
  EXPECT_EQ(n, 24 * 12);
}

TEST(WorldTest, RoomIsClosedAndSeedDependent) {
  for (uint64_t seed : {0ull, 1ull, 2ull, 99ull}) {
    const World w = make_room_world(seed);
    ASSERT_GE(w.quads.size(), 6u + 4 * 5u);
    EXPECT_EQ((w.quads.size() - 6) % 5, 0u);
    EXPECT_EQ(quads_of_kind(w, QuadKind::kFloor).size(), 1u);
    EXPECT_EQ(quads_of_kind(w, QuadKind::kCeiling).size(), 1u);
    EXPECT_EQ(quads_of_kind(w, QuadKind::kWall).size(), 4u);
    expect_closed_from(w, Eigen::Vector3d(0.3, -0.2, 1.5));
    const Eigen::AlignedBox3d b = world_bounds(w);
    EXPECT_NEAR((b.min() - Eigen::Vector3d(-4, -3, 0)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((b.max() - Eigen::Vector3d(4, 3, 3)).norm(), 0.0, 1e-12);
    std::set<uint64_t> seeds;
    for (const TexturedQuad& q : w.quads) seeds.insert(q.texture_seed);
    EXPECT_EQ(seeds.size(), w.quads.size());
    // Boxes keep to the strip near the walls and stay low: the trajectory space is free.
    for (int i : quads_of_kind(w, QuadKind::kBox)) {
      const TexturedQuad& q = w.quads[i];
      for (const Eigen::Vector3d& c :
           {q.origin, q.point_at(q.size_u, 0), q.point_at(0, q.size_v),
            q.point_at(q.size_u, q.size_v)}) {
        const double wall_distance = std::min(kRoomHalfX - std::abs(c.x()),
                                              kRoomHalfY - std::abs(c.y()));
        EXPECT_LE(wall_distance, 0.8 + 1e-9);
        EXPECT_GT(wall_distance, 0.0);
        EXPECT_LE(c.z(), 1.0 + 1e-9);
      }
    }
  }
  // Deterministic for a seed, different across seeds.
  const World a = make_room_world(5), b = make_room_world(5), c = make_room_world(6);
  ASSERT_EQ(a.quads.size(), b.quads.size());
  for (std::size_t i = 0; i < a.quads.size(); ++i) {
    EXPECT_EQ(a.quads[i].origin, b.quads[i].origin);
    EXPECT_EQ(a.quads[i].texture_seed, b.quads[i].texture_seed);
  }
  bool differs = a.quads.size() != c.quads.size();
  for (std::size_t i = 6; !differs && i < a.quads.size(); ++i) {
    differs = (a.quads[i].origin - c.quads[i].origin).norm() > 1e-6;
  }
  EXPECT_TRUE(differs);
}

TEST(WorldTest, CorridorLoopIsClosedAlongTheCentreline) {
  const World w = make_corridor_loop_world(3);
  EXPECT_LE(w.quads.size(), 90u);
  const Eigen::AlignedBox3d b = world_bounds(w);
  EXPECT_NEAR((b.min() - Eigen::Vector3d(-15, -6, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((b.max() - Eigen::Vector3d(15, 6, 3)).norm(), 0.0, 1e-12);
  // Points along the centreline: every ray is caught, and the straight-down ray hits the floor.
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0, -4.75, 1.5), Eigen::Vector3d(13.75, 0, 1.5),
        Eigen::Vector3d(13.75, 4.75, 1.5), Eigen::Vector3d(-7, 4.75, 1.5),
        Eigen::Vector3d(-13.75, -2, 1.5)}) {
    expect_closed_from(w, p);
    RayHit hit;
    ASSERT_TRUE(w.intersect(p, Eigen::Vector3d(0, 0, -1), &hit));
    EXPECT_EQ(w.quads[hit.quad_index].kind, QuadKind::kFloor);
    EXPECT_NEAR(hit.distance, 1.5, 1e-12);
  }
  // Across the corridor the walls are 2.5 m apart (looking from the centreline at 1.9 m
  // height, above any box).
  RayHit left, right;
  ASSERT_TRUE(w.intersect(Eigen::Vector3d(3, -4.75, 1.9), Eigen::Vector3d(0, 1, 0), &left));
  ASSERT_TRUE(w.intersect(Eigen::Vector3d(3, -4.75, 1.9), Eigen::Vector3d(0, -1, 0), &right));
  EXPECT_NEAR(left.distance + right.distance, 2.5, 1e-12);
  // Boxes stay within 0.5 m of a wall.
  for (int i : quads_of_kind(w, QuadKind::kBox)) {
    const TexturedQuad& q = w.quads[i];
    const Eigen::Vector3d c = q.point_at(0.5 * q.size_u, 0.5 * q.size_v);
    const double from_centreline = std::abs(std::abs(c.y()) - 4.75);
    EXPECT_GE(from_centreline, 1.25 - 0.5 - 1e-9);
    EXPECT_LE(c.z(), 1.0 + 1e-9);
  }
}

TEST(WorldTest, SurfaceSamplesLieOnTheirQuadsUniformlyByArea) {
  const World w = make_room_world(11);
  const int n = 20000;
  const std::vector<SurfacePoint> pts = sample_surface(w, n, 4);
  ASSERT_EQ(pts.size(), static_cast<std::size_t>(n));
  double total_area = 0.0;
  for (const TexturedQuad& q : w.quads) total_area += q.area();
  std::vector<int> counts(w.quads.size(), 0);
  for (const SurfacePoint& p : pts) {
    const TexturedQuad& q = w.quads[p.quad_index];
    const Eigen::Vector3d rel = p.point_w - q.origin;
    EXPECT_NEAR(rel.dot(q.normal()), 0.0, 1e-9);
    EXPECT_GE(rel.dot(q.axis_u), -1e-9);
    EXPECT_LE(rel.dot(q.axis_u), q.size_u + 1e-9);
    EXPECT_GE(rel.dot(q.axis_v), -1e-9);
    EXPECT_LE(rel.dot(q.axis_v), q.size_v + 1e-9);
    ++counts[p.quad_index];
  }
  // Floor (48 m^2) and a 6 m^2 ... all counts within 5 sigma of the binomial expectation.
  for (std::size_t i = 0; i < w.quads.size(); ++i) {
    const double p = w.quads[i].area() / total_area;
    const double expected = n * p, sigma = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(counts[i], expected, 5 * sigma + 1) << "quad " << i;
  }
  const std::vector<Eigen::Vector3d> again = sample_surface_points(w, n, 4);
  for (int i = 0; i < n; i += 997) EXPECT_EQ(again[i], pts[i].point_w);
  EXPECT_THROW(sample_surface(w, -1, 0), Error);
  EXPECT_THROW(sample_surface(World(), 3, 0), Error);
  EXPECT_TRUE(sample_surface(World(), 0, 0).empty());
}

TEST(WorldTest, MarkLowTexture) {
  World w = make_room_world(1);
  const std::vector<int> walls = quads_of_kind(w, QuadKind::kWall);
  mark_low_texture(&w, walls);
  for (std::size_t i = 0; i < w.quads.size(); ++i) {
    EXPECT_EQ(w.quads[i].low_texture, w.quads[i].kind == QuadKind::kWall);
  }
  EXPECT_THROW(mark_low_texture(&w, {0, static_cast<int>(w.quads.size())}), Error);
  EXPECT_FALSE(w.quads[0].low_texture);  // nothing changed on a bad index
  EXPECT_TRUE(world_bounds(World()).isEmpty());
}

}  // namespace
}  // namespace geoflow
