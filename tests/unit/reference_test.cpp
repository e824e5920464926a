#include "cast/reference.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <map>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "load/builtin_scenes.h"
#include "load/mesh_readers.h"
#include "requests/requests.h"
#include "scene/camera.h"
#include "shared/raytrace.h"
#include "test_support.h"

namespace vkpick {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// 0: a large triangle at z = -10; 1: a small right triangle at z = -4; 2: a zero-area
// (collinear) triangle at z = -1 in front of both.
Mesh hand_scene() {
  Mesh m;
  m.vertices = {{-10, -10, -10}, {10, -10, -10}, {0, 10, -10}, {0, 0, -4}, {2, 0, -4},
                {0, 2, -4},      {-5, -5, -1},   {0, 0, -1},   {5, 5, -1}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  m.triangle_object = {0, 0, 0};
  m.object_names = {"default"};
  return m;
}

gpu::Ray ray(glm::vec3 o, glm::vec3 d, float tmin = 0, float tmax = kInf) {
  return {glm::vec4(o, tmin), glm::vec4(d, tmax)};
}

struct Expect {
  int prim;
  float t, a, b;
};

TEST(Reference, HandComputedRays) {
  const auto tris = to_gpu_triangles(hand_scene());
  ASSERT_EQ(tris[2].v0.w, 0.0f);
  const std::vector<gpu::Ray> rays = {
      ray({0.5f, 0.5f, 0}, {0, 0, -1}),           // small triangle: (0.5, 0.5) = a(2,0) + b(0,2)
      ray({3, 0, 0}, {0, 0, -1}),                 // large: (13, 10) = a(20,0) + b(10,20)
      ray({0, 0, 0}, {0, 1, 0}),                  // parallel to every plane
      ray({0.5f, 0.5f, -5}, {0, 0, 1}),           // the small one from behind
      ray({0.5f, 0.5f, 0}, {0, 0, -2}, 2.5f),     // tmin skips the small one (t = 2)
      ray({0.5f, 0.5f, 0}, {0, 0, -2}, 0, 1.9f),  // tmax stops before it
      ray({0, 0, 0}, {0, 0, -1}),                 // the small one's vertex v0
      ray({0.5f, 0.5f, 0}, {0, 0, -1}, 4, 4),     // an interval of one point
  };
  const Expect want[] = {
      {1, 4, 0.25f, 0.25f},    {0, 10, 0.4f, 0.5f}, {-1, kInf, 0, 0}, {1, 1, 0.25f, 0.25f},
      {0, 5, 0.2625f, 0.525f}, {-1, kInf, 0, 0},    {1, 4, 0, 0},     {1, 4, 0.25f, 0.25f},
  };
  for (unsigned threads : {1u, 2u}) {
    std::vector<gpu::Hit> hits(rays.size());
    reference_cast_rays(tris, rays, hits, threads);
    for (std::size_t i = 0; i < rays.size(); ++i) {
      EXPECT_EQ(hits[i].prim, want[i].prim) << "ray " << i;
      if (want[i].prim < 0) {
        EXPECT_EQ(hits[i].t, kInf) << "ray " << i;
      } else {
        EXPECT_NEAR(hits[i].t, want[i].t, 1e-6f) << "ray " << i;
      }
      EXPECT_NEAR(hits[i].a, want[i].a, 1e-6f) << "ray " << i;
      EXPECT_NEAR(hits[i].b, want[i].b, 1e-6f) << "ray " << i;
    }
  }
}

gpu::View one_pixel_view(float n, float f) {
  nlohmann::json j = {{"eye", {0.5, 0.5, 0}},
                      {"at", {0.5, 0.5, -1}},
                      {"width", 1},
                      {"height", 1},
                      {"frustum", {{"l", -1}, {"r", 1}, {"b", -1}, {"t", 1}, {"n", n}, {"f", f}}}};
  const CameraSpec c = parse_camera(j, "test");
  return make_gpu_view(view_frame_at(c, 0), c);
}

TEST(Reference, PixelDepthRange) {
  // The single pixel looks straight down -z from (0.5, 0.5, 0): eye depth equals t.
  const auto tris = to_gpu_triangles(hand_scene());
  const glm::uvec2 px[] = {{0, 0}};
  gpu::Hit h[1];
  reference_cast_pixels(tris, one_pixel_view(1, 100), px, h);
  EXPECT_EQ(h[0].prim, 1);
  EXPECT_EQ(h[0].t, 4);
  reference_cast_pixels(tris, one_pixel_view(5, 100), px, h);  // near clips the small one
  EXPECT_EQ(h[0].prim, 0);
  EXPECT_EQ(h[0].t, 10);
  reference_cast_pixels(tris, one_pixel_view(5, 8), px, h);  // and far the large one
  EXPECT_EQ(h[0].prim, -1);
  reference_cast_pixels(tris, one_pixel_view(0.5f, 4), px, h);  // far exactly at the hit
  EXPECT_EQ(h[0].prim, 1);
  std::vector<gpu::Hit> frame(1);
  reference_cast_frame(tris, one_pixel_view(1, 100), frame);
  EXPECT_EQ(frame[0].prim, 1);
}

TEST(Reference, ThreadCountDoesNotChangeResults) {
  const BuiltinScene s = make_builtin("room");
  CameraSpec c = s.camera;
  c.width = 48;
  c.height = 36;
  const gpu::View v = make_gpu_view(view_frame_at(c, 1.3), c);
  const auto tris = to_gpu_triangles(s.mesh);
  std::vector<gpu::Hit> one(c.width * c.height), two(one.size()), all(one.size()),
      seven(one.size());
  reference_cast_frame(tris, v, one, 1);
  reference_cast_frame(tris, v, two, 2);
  reference_cast_frame(tris, v, all, 0);
  reference_cast_frame(tris, v, seven, 7);
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(gpu::Hit)), 0);
  EXPECT_EQ(std::memcmp(one.data(), all.data(), one.size() * sizeof(gpu::Hit)), 0);
  EXPECT_EQ(std::memcmp(one.data(), seven.data(), one.size() * sizeof(gpu::Hit)), 0);
  // A pixel list gives what the frame gives at those pixels.
  std::vector<glm::uvec2> px;
  for (unsigned y = 0; y < c.height; y += 5)
    for (unsigned x = 0; x < c.width; x += 3) px.push_back({x, y});
  std::vector<gpu::Hit> picked(px.size());
  reference_cast_pixels(tris, v, px, picked, 2);
  for (std::size_t i = 0; i < px.size(); ++i) {
    const gpu::Hit& f = one[px[i].y * c.width + px[i].x];
    EXPECT_EQ(picked[i].prim, f.prim);
    EXPECT_EQ(picked[i].t, f.t);
  }
}

TEST(Reference, OutputSizeMustMatch) {
  const auto tris = to_gpu_triangles(hand_scene());
  std::vector<gpu::Hit> out(2);
  const glm::uvec2 px[] = {{0, 0}};
  EXPECT_THROW(reference_cast_pixels(tris, one_pixel_view(1, 9), px, out), std::invalid_argument);
  EXPECT_THROW(reference_cast_frame(tris, one_pixel_view(1, 9), out), std::invalid_argument);
  const gpu::Ray r[] = {ray({0, 0, 0}, {0, 0, -1})};
  EXPECT_THROW(reference_cast_rays(tris, r, out), std::invalid_argument);
}

float diagonal(const Mesh& m) {
  const auto [lo, hi] = mesh_bounds(m);
  return glm::length(hi - lo);
}

// A ray aimed at a triangle's centroid from in front of it hits a triangle no farther
// than that one (the nearest hit can only be nearer).
TEST(Reference, RealMeshesCentroidRays) {
  const auto dir = test::shared_meshes_dir();
  if (dir.empty()) VKPICK_SKIP() << "../shared/meshes is absent: real-mesh test skipped";
  for (const char* file :
       {"stanford-bunny.obj", "armadillo-50k.obj", "spot_triangulated.obj", "teapot.obj",
        "suzanne.obj", "CornellBox-Original.obj", "CornellBox-Sphere.obj"}) {
    if (test::shared_mesh(file).empty()) {
      EXPECT_FALSE(test::in_ci()) << file << " is missing from ../shared/meshes";
      continue;
    }
    const Mesh m = load_obj((dir / file).string());
    const auto tris = to_gpu_triangles(m);
    const float reach = 0.5f * diagonal(m);
    const std::size_t step = std::max<std::size_t>(1, m.triangles.size() / 150);
    std::vector<gpu::Ray> rays;
    std::vector<std::pair<std::uint32_t, float>> own;  // triangle, its own t
    for (std::size_t i = 0; i < m.triangles.size(); i += step) {
      const glm::uvec3& t = m.triangles[i];
      const glm::vec3 p0 = m.vertices[t.x], p1 = m.vertices[t.y], p2 = m.vertices[t.z];
      const glm::vec3 c = (p0 + p1 + p2) / 3.0f;
      const glm::vec3 o = c + reach * geometric_normal(m, static_cast<std::uint32_t>(i));
      const glm::vec3 d = c - o;
      float ti, a, b;
      ASSERT_TRUE(gpu::intersect_triangle(o, d, p0, p1, p2, ti, a, b)) << file << " tri " << i;
      EXPECT_NEAR(ti, 1.0f, 1e-3f) << file << " tri " << i;
      rays.push_back(ray(o, d));
      own.emplace_back(static_cast<std::uint32_t>(i), ti);
    }
    std::vector<gpu::Hit> hits(rays.size());
    reference_cast_rays(tris, rays, hits, 2);
    for (std::size_t k = 0; k < rays.size(); ++k) {
      ASSERT_GE(hits[k].prim, 0) << file << " tri " << own[k].first;
      EXPECT_LE(hits[k].t, own[k].second) << file << " tri " << own[k].first;
      if (hits[k].prim == static_cast<int>(own[k].first)) {
        EXPECT_EQ(hits[k].t, own[k].second);
      }
    }
  }
}

// Rays through the midpoints of shared edges of the bunny, from the side both triangles
// face: a watertight test hits one of them (or something nearer), never falls through
// to a farther triangle.
TEST(Reference, BunnySharedEdgesAreWatertight) {
  VKPICK_REQUIRE_MESH(path, "stanford-bunny.obj");
  const Mesh m = load_obj(path.string());
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> edges;
  for (std::uint32_t i = 0; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t u = m.triangles[i][k], v = m.triangles[i][(k + 1) % 3];
      edges[{std::min(u, v), std::max(u, v)}].push_back(i);
    }
  const float reach = 0.5f * diagonal(m);
  std::vector<gpu::Ray> rays;
  std::size_t seen = 0;
  for (const auto& [e, ts] : edges) {
    if (ts.size() != 2 || seen++ % 331 != 0) continue;
    const glm::vec3 sum = geometric_normal(m, ts[0]) + geometric_normal(m, ts[1]);
    if (glm::length(sum) < 0.5f) continue;  // a sharp fold: no side faces both
    const glm::vec3 mid = (m.vertices[e.first] + m.vertices[e.second]) * 0.5f;
    const glm::vec3 o = mid + reach * glm::normalize(sum);
    rays.push_back(ray(o, mid - o));
  }
  ASSERT_GT(rays.size(), 200u);
  std::vector<gpu::Hit> hits(rays.size());
  reference_cast_rays(to_gpu_triangles(m), rays, hits, 2);
  for (std::size_t k = 0; k < rays.size(); ++k) {
    ASSERT_GE(hits[k].prim, 0) << "ray " << k;
    EXPECT_LE(hits[k].t, 1.0f + 1e-4f) << "ray " << k;
  }
}

// An axis-aligned cube [-h, h]^3 as 12 triangles (two per face), appended to m.
void add_cube(Mesh& m, float h) {
  const std::uint32_t base = static_cast<std::uint32_t>(m.vertices.size());
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back({i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h});
  // Faces by their corner indices (bit 0: x, bit 1: y, bit 2: z), each split on a diagonal.
  const std::uint32_t faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.push_back({base + f[0], base + f[1], base + f[2]});
    m.triangles.push_back({base + f[0], base + f[2], base + f[3]});
    m.triangle_object.push_back(0);
    m.triangle_object.push_back(0);
  }
}

std::vector<gpu::Hit> answer(std::span<const gpu::Triangle> tris, const Query& q, gpu::Ray r) {
  std::vector<gpu::Hit> out(q.slots);
  reference_query_rays(tris, q, {&r, 1}, out, 1);
  return out;
}

TEST(Reference, ARayThroughNestedCubesCrossesFourSurfacesInOrder) {
  Mesh m;
  m.object_names = {"default"};
  add_cube(m, 1);  // triangles 0..11
  add_cube(m, 2);  // 12..23
  const auto tris = to_gpu_triangles(m);
  // Along +x from x = -5 at (y, z) = (0.3, 0.1): it enters the outer cube at x = -2 (t 3),
  // the inner at -1 (t 4), leaves it at 1 (t 6) and the outer at 2 (t 7), each face once.
  const gpu::Ray r = ray({-5, 0.3f, 0.1f}, {1, 0, 0});
  const auto hits = answer(tris, Query::hits(8), r);
  const float want_t[] = {3, 4, 6, 7};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(hits[k].t, want_t[k]) << k;
    EXPECT_EQ(hits[k].prim >= 12, k == 0 || k == 3) << k;  // outer, inner, inner, outer
  }
  for (int k = 4; k < 8; ++k) EXPECT_EQ(hits[k].prim, -1) << k;
  // K = 2 is the first two; the nearest query is the first; tmax 5 keeps two; any: a hit.
  const auto two = answer(tris, Query::hits(2), r);
  EXPECT_EQ(two[0].prim, hits[0].prim);
  EXPECT_EQ(two[1].prim, hits[1].prim);
  EXPECT_EQ(answer(tris, Query::nearest(), r)[0].prim, hits[0].prim);
  const auto cut = answer(tris, Query::hits(8), ray({-5, 0.3f, 0.1f}, {1, 0, 0}, 0, 5));
  EXPECT_EQ(cut[1].t, 4.0f);
  EXPECT_EQ(cut[2].prim, -1);
  EXPECT_GE(answer(tris, Query::any(), r)[0].prim, 0);
  EXPECT_EQ(answer(tris, Query::any(), ray({-5, 3, 0}, {1, 0, 0}))[0].prim, -1);
}

TEST(Reference, ARayAlongAFaceDiagonalReportsBothHalvesAtOneT) {
  Mesh m;
  m.object_names = {"default"};
  add_cube(m, 1);
  const auto tris = to_gpu_triangles(m);
  // Straight down at x = z = 0.25: the top face (corners 2, 3, 7, 6) is split along its
  // diagonal 2-7, the line x = z, and the bottom face (0, 1, 5, 4) along 0-5, the same
  // line, so the ray runs through both diagonals and both halves of each face accept it.
  const gpu::Ray r = ray({0.25f, 5, 0.25f}, {0, -1, 0});
  const auto hits = answer(tris, Query::hits(8), r);
  int n = 0;
  while (n < 8 && hits[n].prim >= 0) ++n;
  ASSERT_EQ(n, 4);
  EXPECT_EQ(hits[0].t, 4.0f);
  EXPECT_EQ(hits[1].t, 4.0f);
  EXPECT_LT(hits[0].prim, hits[1].prim);
  EXPECT_EQ(hits[2].t, 6.0f);
  EXPECT_EQ(hits[3].t, 6.0f);
  // Two distinct t: a closed surface crossed twice.
  const HitsSpec all = HitsSpec::every(3);
  const RayHits listed = ray_hits(all, std::span<const gpu::Hit>(hits).first(4));
  EXPECT_TRUE(listed.truncated);
  ASSERT_EQ(listed.hits.size(), 3u);
  EXPECT_FALSE(listed.shared(0));
  EXPECT_TRUE(listed.shared(1));
  EXPECT_FALSE(listed.shared(2));
}

}  // namespace
}  // namespace vkpick
