// The watertightness sweep on the CPU reference: no ray aimed at a shared vertex or edge
// of a closed mesh may pass through it (docs/conventions.md, "Intersection").
#include <gtest/gtest.h>

#include "cast/reference.h"
#include "watertight_support.h"

namespace vkpick::test {
namespace {

// The CPU reference's hits of the aimed rays.
std::vector<gpu::Hit> cast_aimed(const Mesh& mesh, const std::vector<AimedRay>& aimed) {
  std::vector<gpu::Ray> rays;
  for (const AimedRay& a : aimed) rays.push_back(a.ray);
  std::vector<gpu::Hit> hits(rays.size());
  reference_cast_rays(to_gpu_triangles(mesh), rays, hits);
  return hits;
}

void expect_all_hit_incident(const Mesh& mesh, const std::vector<AimedRay>& aimed) {
  const std::vector<gpu::Hit> hits = cast_aimed(mesh, aimed);
  std::size_t failures = 0;
  for (std::size_t i = 0; i < hits.size(); ++i) {
    const bool ok = hits[i].prim >= 0 && aimed[i].incident.count(hits[i].prim) == 1 &&
                    std::abs(hits[i].t - 1.0f) < 1e-4f;
    if (!ok && ++failures <= 10)
      ADD_FAILURE() << mesh.source << ": ray at " << aimed[i].what << " got prim " << hits[i].prim
                    << " t " << hits[i].t;
  }
  EXPECT_EQ(failures, 0u) << "of " << hits.size() << " rays";
}

TEST(Watertight, UvSphereVerticesAndEdgesCpu) {
  for (float r : {1.0f, 1e-3f, 250.0f}) {
    const Mesh sphere = uv_sphere(24, 48, r, glm::vec3(0.3f, -0.7f, 1.1f) * r);
    const auto aimed = rays_at_vertices_and_edges(sphere, 3.0f * r);
    ASSERT_GT(aimed.size(), 3000u);
    expect_all_hit_incident(sphere, aimed);
  }
}

TEST(Watertight, GridCubeVerticesAndEdgesCpu) {
  const Mesh cube = grid_cube(8, 1.0f);
  expect_all_hit_incident(cube, rays_at_vertices_and_edges(cube, 2.5f));
}

TEST(Watertight, GridCubeExactAxisRaysCpu) {
  const int n = 8;
  const float h = 1.0f, distance = 5.0f;
  const Mesh cube = grid_cube(n, h);
  const auto aimed = exact_rays_at_cube_grid(n, h, distance);
  const std::vector<gpu::Hit> hits = cast_aimed(cube, aimed);
  std::size_t failures = 0;
  for (std::size_t i = 0; i < hits.size(); ++i)
    if (!(hits[i].prim >= 0 && std::abs(hits[i].t - (distance - h)) <= 1e-6f) && ++failures <= 10)
      ADD_FAILURE() << "ray " << aimed[i].what << " got prim " << hits[i].prim << " t "
                    << hits[i].t;
  EXPECT_EQ(failures, 0u) << "of " << hits.size() << " rays";
}

}  // namespace
}  // namespace vkpick::test
