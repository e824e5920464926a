// The watertightness sweep on the Vulkan engine: the same rays as the CPU test
// (tests/unit/watertight_test.cpp), each must hit, and the engine must agree with the
// reference ray by ray.
#include "../unit/watertight_support.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

class WatertightGpu : public ValidationCheck {};

void sweep(const Mesh& mesh, const std::vector<AimedRay>& aimed, bool exact_axis, float exact_t) {
  const std::vector<gpu::Triangle> tris = to_gpu_triangles(mesh);
  std::vector<gpu::Ray> rays;
  for (const AimedRay& a : aimed) rays.push_back(a.ray);
  std::vector<gpu::Hit> gpu_hits(rays.size()), ref_hits(rays.size());
  EngineScene scene(context(), tris);
  scene.query_rays(EngineScene::kNearest, rays, gpu_hits);
  reference_cast_rays(tris, rays, ref_hits);
  std::size_t failures = 0;
  for (std::size_t i = 0; i < gpu_hits.size(); ++i) {
    const gpu::Hit& h = gpu_hits[i];
    const bool ok = exact_axis ? h.prim >= 0 && std::abs(h.t - exact_t) <= 1e-6f
                               : h.prim >= 0 && aimed[i].incident.count(h.prim) == 1 &&
                                     std::abs(h.t - 1.0f) < 1e-4f;
    if (!ok && ++failures <= 10)
      ADD_FAILURE() << mesh.source << ": ray at " << aimed[i].what << " got prim " << h.prim
                    << " t " << h.t;
  }
  EXPECT_EQ(failures, 0u) << "of " << gpu_hits.size() << " rays";
  expect_same_hits(gpu_hits, ref_hits, mesh.source);
}

TEST_F(WatertightGpu, UvSphereVerticesAndEdges) {
  const Mesh sphere = uv_sphere(24, 48, 1.0f, glm::vec3(0.3f, -0.7f, 1.1f));
  sweep(sphere, rays_at_vertices_and_edges(sphere, 3.0f), false, 0);
}

TEST_F(WatertightGpu, GridCubeVerticesAndEdges) {
  const Mesh cube = grid_cube(8, 1.0f);
  sweep(cube, rays_at_vertices_and_edges(cube, 2.5f), false, 0);
}

TEST_F(WatertightGpu, GridCubeExactAxisRays) {
  const Mesh cube = grid_cube(8, 1.0f);
  sweep(cube, exact_rays_at_cube_grid(8, 1.0f, 5.0f), true, 4.0f);
}

}  // namespace
}  // namespace vkpick::test
