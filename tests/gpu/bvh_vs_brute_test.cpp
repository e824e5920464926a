// The BVH path against the brute-force path (the oracle), through the host's engine
// client: every pixel of a frame and a set of arbitrary rays, hit for hit and bit for bit
// (same triangle, same t, same barycentrics), on random soups, the builtin scenes and the
// real meshes of ../shared/meshes.
#include <algorithm>
#include <cstring>

#include "load/builtin_scenes.h"
#include "load/mesh_readers.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

class BvhVsBrute : public ValidationCheck {};

bool same_bits(const gpu::Hit& a, const gpu::Hit& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Returns the number of hits, so callers can assert the scene was seen.
size_t expect_identical(const std::vector<gpu::Hit>& bvh, const std::vector<gpu::Hit>& brute,
                        const std::string& what) {
  EXPECT_EQ(bvh.size(), brute.size());
  size_t hits = 0, failures = 0;
  for (size_t i = 0; i < bvh.size() && i < brute.size(); ++i) {
    hits += brute[i].prim >= 0;
    if (!same_bits(bvh[i], brute[i]) && ++failures <= 10) {
      const gpu::Hit &g = bvh[i], &r = brute[i];
      ADD_FAILURE() << what << ": ray " << i << ": bvh (t " << g.t << ", prim " << g.prim << ", a "
                    << g.a << ", b " << g.b << ") vs brute (t " << r.t << ", prim " << r.prim
                    << ", a " << r.a << ", b " << r.b << ")";
    }
  }
  EXPECT_EQ(failures, 0u) << what;
  return hits;
}

std::vector<gpu::Hit> frame(EngineScene& scene, const gpu::View& view) {
  std::vector<gpu::Hit> hits(size_t(view.size.x) * view.size.y);
  scene.query_frame(EngineScene::kNearest, view, 0, hits);
  return hits;
}

// Random rays from around the mesh's box towards points inside it; some with a clip range.
std::vector<gpu::Ray> rays_through(const Mesh& mesh, size_t count, uint32_t seed) {
  const auto [lo, hi] = mesh_bounds(mesh);
  // A flat mesh (builtin:tri) still gets origins off its plane.
  const glm::vec3 centre = 0.5f * (lo + hi);
  const glm::vec3 half = glm::max(0.5f * (hi - lo), glm::vec3(0.25f * glm::length(hi - lo)));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  auto point = [&](float k) {
    return centre + k * glm::vec3(unit(rng), unit(rng), unit(rng)) * half;
  };
  std::vector<gpu::Ray> rays(count);
  for (size_t i = 0; i < count; ++i) {
    const glm::vec3 o = point(2.0f), target = point(0.8f);
    glm::vec3 d = target - o;
    if (i % 5 == 0) d[i % 3] = 0.0f;  // parallel to an axis plane
    const float tmax = i % 7 == 0 ? 1.0f : INFINITY;
    rays[i].origin = glm::vec4(o, i % 11 == 0 ? 0.5f : 0.0f);
    rays[i].direction = glm::vec4(d, tmax);
  }
  return rays;
}

// A frame and random rays through both paths.
size_t compare(const Mesh& mesh, const CameraSpec& cam, const std::string& what,
               size_t ray_count = 3000) {
  const auto tris = to_gpu_triangles(mesh);
  EngineScene bvh(context(), tris, Accel::bvh);
  EngineScene brute(context(), tris, Accel::brute);
  EXPECT_EQ(bvh.stats().accel, uint32_t(VKP_ACCEL_BVH));
  EXPECT_EQ(brute.stats().accel, uint32_t(VKP_ACCEL_BRUTE));
  expect_memory_paths(bvh, what + " bvh");
  expect_memory_paths(brute, what + " brute");
  const gpu::View view = make_gpu_view(view_frame_at(cam, 0.0), cam);
  const size_t hits = expect_identical(frame(bvh, view), frame(brute, view), what + " frame");
  // Under ctest's gpu.tiles.* run (VKPICK_TILES=always) the frame went through the bins.
  if (tiles_always_env()) {
    EXPECT_EQ(bvh.stats().tile_frames, 1u) << what;
  }
  const auto rays = rays_through(mesh, ray_count, 17);
  std::vector<gpu::Hit> a(rays.size()), b(rays.size());
  bvh.query_rays(EngineScene::kNearest, rays, a);
  brute.query_rays(EngineScene::kNearest, rays, b);
  EXPECT_GT(expect_identical(a, b, what + " rays"), ray_count / 20) << what;
  return hits;
}

TEST_F(BvhVsBrute, RandomSoups) {
  for (uint32_t seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    const Mesh mesh = random_soup(seed, 2000);
    const CameraSpec cam = look_at_camera({0.3f, 0.2f, 3.0f}, {0, 0, 0}, 64, 48, 0.5f, 10.0f, 0.4f);
    EXPECT_GT(compare(mesh, cam, "soup seed " + std::to_string(seed)), 300u);
  }
}

TEST_F(BvhVsBrute, TinyAndHugeCoordinates) {
  for (float scale : {1e-4f, 1e-2f, 1e2f, 1e5f}) {
    const BuiltinScene soup = scaled_soup(9, 1000, scale, 48, 36);
    EXPECT_GT(compare(soup.mesh, soup.camera, "scale " + std::to_string(scale)), 100u);
  }
}

TEST_F(BvhVsBrute, BuiltinScenes) {
  for (const std::string name : {"room", "spheres?n=200", "tri"}) {
    const BuiltinScene scene = builtin_at(name, 80, 60);
    EXPECT_GT(compare(scene.mesh, scene.camera, "builtin:" + name), 20u) << name;
  }
}

TEST_F(BvhVsBrute, SharedMeshes) {
  const auto files = shared_obj_files();
  if (files.empty()) VKPICK_SKIP() << "../shared/meshes is absent: real-mesh comparison skipped";
  for (const auto& f : files) {
    const Mesh mesh = load_obj(f.string());
    const CameraSpec cam = framing_camera(mesh, 96, 72);
    EXPECT_GT(compare(mesh, cam, f.filename().string()), 100u) << f;
  }
}

}  // namespace
}  // namespace vkpick::test
