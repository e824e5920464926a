// The Vulkan compute shader against the CPU reference, every pixel, ray by ray.
#include <algorithm>

#include "load/builtin_scenes.h"
#include "load/mesh_readers.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

class GpuVsReference : public ValidationCheck {};

std::vector<gpu::Hit> gpu_frame(const std::vector<gpu::Triangle>& tris, const gpu::View& view) {
  EngineScene scene(context(), tris);
  expect_memory_paths(scene, "gpu frame");
  std::vector<gpu::Hit> hits(size_t(view.size.x) * view.size.y);
  scene.query_frame(EngineScene::kNearest, view, 0, hits);
  return hits;
}

std::vector<gpu::Hit> reference_frame(const std::vector<gpu::Triangle>& tris,
                                      const gpu::View& view) {
  std::vector<gpu::Hit> hits(size_t(view.size.x) * view.size.y);
  reference_cast_frame(tris, view, hits);
  return hits;
}

size_t compare_frame(const Mesh& mesh, const CameraSpec& cam, const std::string& what) {
  const gpu::View view = make_gpu_view(view_frame_at(cam, 0.0), cam);
  const auto tris = to_gpu_triangles(mesh);
  return expect_same_hits(gpu_frame(tris, view), reference_frame(tris, view), what);
}

TEST_F(GpuVsReference, RandomSoups) {
  for (uint32_t seed : {1u, 2u, 3u, 4u}) {
    const Mesh mesh = random_soup(seed, 400);
    const CameraSpec cam = look_at_camera({0.3f, 0.2f, 3.0f}, {0, 0, 0}, 48, 40, 0.5f, 10.0f, 0.4f);
    const size_t hits = compare_frame(mesh, cam, "soup seed " + std::to_string(seed));
    EXPECT_GT(hits, 100u) << "the camera should see the soup";
  }
}

TEST_F(GpuVsReference, TinyAndHugeCoordinates) {
  for (float scale : {1e-3f, 1e3f}) {
    const BuiltinScene soup = scaled_soup(7, 200, scale, 40, 30);
    EXPECT_GT(compare_frame(soup.mesh, soup.camera, "scale " + std::to_string(scale)), 50u);
  }
}

TEST_F(GpuVsReference, BuiltinScenes) {
  for (const std::string name : {"room", "spheres?n=27", "tri"}) {
    const BuiltinScene scene = builtin_at(name, 64, 48);
    EXPECT_GT(compare_frame(scene.mesh, scene.camera, "builtin:" + name), 20u) << name;
  }
}

// More triangles than llvmpipe's 65,535 loop iterations: the nearest is the last one.
TEST_F(GpuVsReference, NearestTriangleBeyondLoopLimit) {
  Mesh mesh;
  mesh.object_names = {"default"};
  const uint32_t n = 70'000;
  for (uint32_t i = 0; i < n; ++i) {
    const float z = (i + 1 == n) ? -2.0f : -50.0f - 0.001f * float(i);
    const uint32_t base = uint32_t(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), {{-100, -100, z}, {100, -100, z}, {0, 100, z}});
    mesh.triangles.push_back({base, base + 1, base + 2});
    mesh.triangle_object.push_back(0);
  }
  const CameraSpec cam = look_at_camera({0, 0, 0}, {0, 0, -1}, 8, 8, 0.5f, 1000.0f);
  const gpu::View view = make_gpu_view(view_frame_at(cam, 0.0), cam);
  const auto tris = to_gpu_triangles(mesh);
  const auto hits = gpu_frame(tris, view);
  for (const auto& h : hits) {
    EXPECT_EQ(h.prim, int(n - 1));
    // The plane z = -2 is at eye depth 2: t = 2 / dot(d, -z) is at least 2.
    EXPECT_GE(h.t, 2.0f);
  }
  expect_same_hits(hits, reference_frame(tris, view), "70,000 triangles");
}

TEST_F(GpuVsReference, ArbitraryRays) {
  const Mesh mesh = random_soup(11, 300);
  const auto tris = to_gpu_triangles(mesh);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::vector<gpu::Ray> rays(5000);
  for (auto& r : rays) {
    const glm::vec3 o(2.0f * unit(rng), 2.0f * unit(rng), 2.0f * unit(rng));
    const glm::vec3 target(0.5f * unit(rng), 0.5f * unit(rng), 0.5f * unit(rng));
    const float tmin = (rng() % 4 == 0) ? 0.5f : 0.0f;
    const float tmax = (rng() % 4 == 0) ? 1.5f : INFINITY;
    r.origin = glm::vec4(o, tmin);
    r.direction = glm::vec4((target - o) * (0.5f + unit(rng) * 0.4f + 0.5f), tmax);  // not unit
  }
  EngineScene scene(context(), tris);
  std::vector<gpu::Hit> gpu_hits(rays.size()), ref_hits(rays.size());
  scene.query_rays(EngineScene::kNearest, rays, gpu_hits);
  reference_cast_rays(tris, rays, ref_hits);
  EXPECT_GT(expect_same_hits(gpu_hits, ref_hits, "rays"), 500u);
}

TEST_F(GpuVsReference, PixelListEqualsFrame) {
  BuiltinScene scene = make_builtin("room");
  CameraSpec cam = scene.camera;
  cam.width = 40;
  cam.height = 30;
  const gpu::View view = make_gpu_view(view_frame_at(cam, 0.0), cam);
  const auto tris = to_gpu_triangles(scene.mesh);
  const auto frame = gpu_frame(tris, view);
  std::vector<glm::uvec2> pixels;
  for (uint32_t y = 0; y < cam.height; y += 3)
    for (uint32_t x = 0; x < cam.width; x += 7) pixels.push_back({x, y});
  EngineScene s(context(), tris);
  std::vector<gpu::Hit> hits(pixels.size());
  s.query_pixels(EngineScene::kNearest, view, pixels, hits);
  for (size_t i = 0; i < pixels.size(); ++i) {
    const gpu::Hit& f = frame[size_t(pixels[i].y) * cam.width + pixels[i].x];
    EXPECT_EQ(hits[i].prim, f.prim);
    EXPECT_EQ(hits[i].t, f.t);
  }
}

// The real meshes of ../shared/meshes, when present.
TEST_F(GpuVsReference, SharedMeshes) {
  const auto files = shared_obj_files();
  if (files.empty()) VKPICK_SKIP() << "../shared/meshes is absent: real-mesh comparison skipped";
  for (const auto& f : files) {
    const Mesh mesh = load_obj(f.string());
    const CameraSpec cam = framing_camera(mesh, 48, 36);
    EXPECT_GT(compare_frame(mesh, cam, f.filename().string()), 50u) << f;
  }
}

}  // namespace
}  // namespace vkpick::test
