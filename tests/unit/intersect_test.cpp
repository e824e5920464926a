// The watertight ray-triangle test of shared/raytrace.h and the rules around it (range,
// ties, zero-area triangles), against hits worked out by hand.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "cast/reference.h"
#include "scene/mesh.h"
#include "shared/raytrace.h"
#include "test_support.h"

namespace vkpick {
namespace {

using glm::vec3;

struct Result {
  bool hit;
  float t, a, b;
};

Result isect(vec3 o, vec3 d, vec3 p0, vec3 p1, vec3 p2) {
  Result r{false, -1, -1, -1};
  r.hit = gpu::intersect_triangle(o, d, p0, p1, p2, r.t, r.a, r.b);
  return r;
}

void expect_hit(const Result& r, float t, float a, float b, float tol = 0) {
  ASSERT_TRUE(r.hit);
  EXPECT_NEAR(r.t, t, tol);
  EXPECT_NEAR(r.a, a, tol);
  EXPECT_NEAR(r.b, b, tol);
}

// The right triangle (0,0,z) (1,0,z) (0,1,z): p - v0 = (px, py), so a = px, b = py.
constexpr vec3 A0{0, 0, -2}, A1{1, 0, -2}, A2{0, 1, -2};

TEST(Intersect, ASliverSeenEdgeOnIsNoHitForARayFarFromIt) {
  // A sliver (its third vertex 1e-4 of its size off the first edge) and a ray parallel to
  // the y = 18.75 plane, 16.5 units above it: in float, two of the three edge functions
  // round to zero and the sign test alone would report a hit "at v1". The double-precision
  // recomputation of zero edge functions gives their true signs, which are mixed.
  const vec3 v0{5.141605f, 2.26269f, -1.5038564f};
  const vec3 v1{5.130413f, 2.2556293f, -1.5137256f};
  const vec3 v2{5.136009f, 2.2591605f, -1.508791f};
  const vec3 o{24.38224f, 18.751629f, 17.10342f};
  const vec3 d{-31.828396f, 0.0f, -20.484922f};
  EXPECT_FALSE(isect(o, d, v0, v1, v2).hit);
  EXPECT_FALSE(isect(o, d, v2, v1, v0).hit);
}

TEST(Intersect, StraightHit) {
  expect_hit(isect({0.25f, 0.25f, 0}, {0, 0, -1}, A0, A1, A2), 2, 0.25f, 0.25f);
}

TEST(Intersect, ObliqueHit) {
  // o + t d = (0.25, 0.5, -2) at t = 1.
  expect_hit(isect({0, 0, 0}, {0.25f, 0.5f, -2}, A0, A1, A2), 1, 0.25f, 0.5f, 1e-6f);
  // A direction of length 4 halves the parameter: t is in units of |d|.
  expect_hit(isect({0, 0, 0}, {0.5f, 1, -4}, A0, A1, A2), 0.5f, 0.25f, 0.5f, 1e-6f);
}

TEST(Intersect, BarycentricsOfAGeneralTriangle) {
  // v0 = (1,0), v1 = (3,1), v2 = (0,2) at z = -3; p = (1.5, 1): 2a - b = 0.5, a + 2b = 1,
  // so a = 0.4, b = 0.3.
  expect_hit(isect({1.5f, 1, 0}, {0, 0, -1}, {1, 0, -3}, {3, 1, -3}, {0, 2, -3}), 3, 0.4f, 0.3f,
             1e-6f);
  // The same seen from behind (both faces count).
  expect_hit(isect({1.5f, 1, -7}, {0, 0, 1}, {1, 0, -3}, {3, 1, -3}, {0, 2, -3}), 4, 0.4f, 0.3f,
             1e-6f);
}

TEST(Intersect, Misses) {
  EXPECT_FALSE(isect({2, 2, 0}, {0, 0, -1}, A0, A1, A2).hit);        // beside it
  EXPECT_FALSE(isect({0.6f, 0.6f, 0}, {0, 0, -1}, A0, A1, A2).hit);  // past the hypotenuse
  EXPECT_FALSE(isect({-0.01f, 0.5f, 0}, {0, 0, -1}, A0, A1, A2).hit);
}

TEST(Intersect, RayParallelToThePlane) {
  EXPECT_FALSE(isect({0.2f, 0.2f, -2}, {1, 0, 0}, A0, A1, A2).hit);   // in the plane
  EXPECT_FALSE(isect({-1, 0.2f, -2}, {1, 0.1f, 0}, A0, A1, A2).hit);  // in the plane, crossing
  EXPECT_FALSE(isect({0.2f, 0.2f, -1}, {1, 0, 0}, A0, A1, A2).hit);   // above the plane
}

TEST(Intersect, TriangleBehindTheEye) {
  EXPECT_FALSE(isect({0.25f, 0.25f, -3}, {0, 0, -1}, A0, A1, A2).hit);
  EXPECT_FALSE(isect({0.25f, 0.25f, 0}, {0, 0, 1}, A0, A1, A2).hit);
  // An origin on the triangle is t = 0, which is not a hit (t > 0 strictly).
  EXPECT_FALSE(isect({0.25f, 0.25f, -2}, {0, 0, -1}, A0, A1, A2).hit);
}

TEST(Intersect, ExactlyOnAnEdgeOrAVertex) {
  const vec3 p0{0, 0, -1}, p1{1, 0, -1}, p2{0, 1, -1};
  expect_hit(isect({0.5f, 0, 0}, {0, 0, -1}, p0, p1, p2), 1, 0.5f, 0);        // edge v0 v1
  expect_hit(isect({0, 0.5f, 0}, {0, 0, -1}, p0, p1, p2), 1, 0, 0.5f);        // edge v0 v2
  expect_hit(isect({0.5f, 0.5f, 0}, {0, 0, -1}, p0, p1, p2), 1, 0.5f, 0.5f);  // edge v1 v2
  expect_hit(isect({0, 0, 0}, {0, 0, -1}, p0, p1, p2), 1, 0, 0);              // vertex v0
  expect_hit(isect({1, 0, 0}, {0, 0, -1}, p0, p1, p2), 1, 1, 0);              // vertex v1
  expect_hit(isect({0, 1, 0}, {0, 0, -1}, p0, p1, p2), 1, 0, 1);              // vertex v2
}

TEST(Intersect, SharedDiagonalHitsBothHalvesOfASquare) {
  const vec3 s0{0, 0, -1}, s1{1, 0, -1}, s2{1, 1, -1}, s3{0, 1, -1};
  // (0.5, 0.5) lies on the shared diagonal s0 s2. In (s0, s1, s2):
  // (0.5, 0.5) = a (1, 0) + b (1, 1) gives a = 0, b = 0.5.
  expect_hit(isect({0.5f, 0.5f, 0}, {0, 0, -1}, s0, s1, s2), 1, 0, 0.5f);
  // In (s0, s2, s3): (0.5, 0.5) = a (1, 1) + b (0, 1) gives a = 0.5, b = 0.
  expect_hit(isect({0.5f, 0.5f, 0}, {0, 0, -1}, s0, s2, s3), 1, 0.5f, 0);
}

// Triangles lying in each axis plane: a formula that divides by (v1.x - v0.x) or by a
// direction component breaks exactly here.
TEST(Intersect, AxisAlignedTrianglesInEachPlane) {
  // x = 2 plane, v1 - v0 = (0,1,0), v2 - v0 = (0,0,1).
  const vec3 x0{2, 0, 0}, x1{2, 1, 0}, x2{2, 0, 1};
  expect_hit(isect({0, 0.25f, 0.5f}, {1, 0, 0}, x0, x1, x2), 2, 0.25f, 0.5f);
  expect_hit(isect({0, 0, 0}, {2, 0.25f, 0.5f}, x0, x1, x2), 1, 0.25f, 0.5f, 1e-6f);
  expect_hit(isect({5, 0.25f, 0.5f}, {-1, 0, 0}, x0, x1, x2), 3, 0.25f, 0.5f);
  // y = 3 plane, v1 - v0 = (0,0,1), v2 - v0 = (1,0,0).
  const vec3 y0{0, 3, 0}, y1{0, 3, 1}, y2{1, 3, 0};
  expect_hit(isect({0.5f, 0, 0.25f}, {0, 1, 0}, y0, y1, y2), 3, 0.25f, 0.5f);
  expect_hit(isect({0, 0, 0}, {0.5f, 3, 0.25f}, y0, y1, y2), 1, 0.25f, 0.5f, 1e-6f);
  // z = -4 plane.
  const vec3 z0{0, 0, -4}, z1{1, 0, -4}, z2{0, 1, -4};
  expect_hit(isect({0.25f, 0.5f, 0}, {0, 0, -1}, z0, z1, z2), 4, 0.25f, 0.5f);
  expect_hit(isect({0.25f, 0.5f, -8}, {0, 0, 1}, z0, z1, z2), 4, 0.25f, 0.5f);
  // A triangle with v1.x == v0.x that is not in an axis plane.
  expect_hit(isect({0, 0.25f, 0}, {0, 0, -1}, {0, 0, -1}, {0, 1, -1}, {1, 0, -3}), 1, 0.25f, 0);
}

TEST(Intersect, DepthRangeThroughInRange) {
  // depth = t * depth_scale, accepted in [lo, hi] inclusive.
  EXPECT_TRUE(gpu::in_range(2, 0.5f, 1, 1));
  EXPECT_TRUE(gpu::in_range(4, 0.5f, 1, 2));
  EXPECT_FALSE(gpu::in_range(4.5f, 0.5f, 1, 2));
  EXPECT_FALSE(gpu::in_range(1.5f, 0.5f, 1, 2));
  EXPECT_TRUE(gpu::in_range(3, 1, 0, std::numeric_limits<float>::infinity()));
}

TEST(Intersect, NearAndFarClipThroughTheReference) {
  // Triangles at depth 2 (index 0) and 5 (index 1) straight ahead; depth_scale 1.
  Mesh m;
  m.vertices = {{-1, -1, -2}, {1, -1, -2}, {0, 1, -2}, {-1, -1, -5}, {1, -1, -5}, {0, 1, -5}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  const auto tris = to_gpu_triangles(m);
  const vec3 o{0, 0, 0}, d{0, 0, -1};
  EXPECT_EQ(reference_nearest(tris, o, d, 1, 1, 10).prim, 0);
  EXPECT_EQ(reference_nearest(tris, o, d, 1, 2, 10).prim, 0);     // n exactly at the hit
  EXPECT_EQ(reference_nearest(tris, o, d, 1, 2.5f, 10).prim, 1);  // the near one is clipped
  EXPECT_EQ(reference_nearest(tris, o, d, 1, 2.5f, 5).prim, 1);   // f exactly at the hit
  EXPECT_EQ(reference_nearest(tris, o, d, 1, 2.5f, 4.9f).prim, -1);
  EXPECT_EQ(reference_nearest(tris, o, d, 1, 0.1f, 1.9f).prim, -1);
  // depth_scale 0.5: eye depth is half the ray parameter.
  EXPECT_EQ(reference_nearest(tris, o, d, 0.5f, 1.5f, 10).prim, 1);
}

TEST(Intersect, TieGoesToTheLowestIndex) {
  EXPECT_TRUE(gpu::hit_closer(1, 0, 1, 1));
  EXPECT_FALSE(gpu::hit_closer(1, 1, 1, 0));
  EXPECT_TRUE(gpu::hit_closer(0.5f, 7, 1, 0));
  EXPECT_TRUE(gpu::hit_closer(1, 3, std::numeric_limits<float>::infinity(), -1));
  // Two coincident triangles (indices 1 and 2) in front of a farther one (index 0).
  Mesh m;
  m.vertices = {{-1, -1, -9}, {1, -1, -9}, {0, 1, -9}, {-1, -1, -3}, {1, -1, -3}, {0, 1, -3}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {3, 4, 5}};
  const auto tris = to_gpu_triangles(m);
  const gpu::Hit h = reference_nearest(tris, {0, 0, 0}, {0, 0, -1}, 1, 0, 100);
  EXPECT_EQ(h.prim, 1);
  EXPECT_EQ(h.t, 3);
}

TEST(Intersect, ZeroAreaTrianglesNeverHit) {
  Mesh m;
  // 0: collinear, 1: a repeated vertex, 2: a real triangle behind both, 3: very thin but
  // with a non-zero float cross product, off the ray.
  m.vertices = {{-1, -1, -1}, {0, 0, -1}, {1, 1, -1}, {-2, -2, -4},   {2, -2, -4},
                {0, 2, -4},   {5, 0, -2}, {6, 0, -2}, {7, 1e-30f, -2}};
  m.triangles = {{0, 1, 2}, {0, 0, 2}, {3, 4, 5}, {6, 7, 8}};
  const auto tris = to_gpu_triangles(m);
  EXPECT_EQ(tris[0].v0.w, 0.0f);
  EXPECT_EQ(tris[1].v0.w, 0.0f);
  EXPECT_EQ(tris[2].v0.w, 1.0f);
  EXPECT_EQ(tris[3].v0.w, 1.0f);
  EXPECT_EQ(glm::vec3(tris[2].v1), glm::vec3(2, -2, -4));
  // The ray through (0, 0) meets the collinear triangles' line, but they are skipped.
  const gpu::Hit h = reference_nearest(tris, {0, 0, 0}, {0, 0, -1}, 1, 0, 100);
  EXPECT_EQ(h.prim, 2);
  EXPECT_EQ(h.t, 4);
}

TEST(Intersect, MissIsInfinityAndMinusOne) {
  Mesh m;
  m.vertices = {{0, 0, -1}, {1, 0, -1}, {0, 1, -1}};
  m.triangles = {{0, 1, 2}};
  const gpu::Hit h = reference_nearest(to_gpu_triangles(m), {5, 5, 0}, {0, 0, -1}, 1, 0, 100);
  EXPECT_EQ(h.prim, -1);
  EXPECT_EQ(h.t, std::numeric_limits<float>::infinity());
  EXPECT_EQ(h.a, 0);
  EXPECT_EQ(h.b, 0);
}

}  // namespace
}  // namespace vkpick
