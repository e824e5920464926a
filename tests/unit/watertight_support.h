// Closed meshes with shared vertices and the rays the watertightness sweep casts at them:
// one ray at every vertex and every edge midpoint from outside, plus axis-aligned rays
// that pass exactly (no rounding) through the shared grid edges and vertices of a cube.
// Used by the CPU test (tests/unit/watertight_test.cpp) and the GPU test
// (tests/gpu/watertight_gpu_test.cpp).
#ifndef VKPICK_TESTS_UNIT_WATERTIGHT_SUPPORT_H
#define VKPICK_TESTS_UNIT_WATERTIGHT_SUPPORT_H

#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "scene/mesh.h"
#include "shared/types.h"

namespace vkpick::test {

// A UV sphere of radius r: `stacks` rings of latitude, `slices` of longitude, the poles
// shared by their fans, every vertex shared by its neighbours; outward winding.
inline Mesh uv_sphere(int stacks, int slices, float r, glm::vec3 centre) {
  Mesh m;
  m.source = "uv-sphere";
  m.vertices.push_back(centre + glm::vec3(0, r, 0));  // north pole
  for (int i = 1; i < stacks; ++i) {
    const double phi = std::numbers::pi * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double theta = 2 * std::numbers::pi * j / slices;
      m.vertices.push_back(centre +
                           r * glm::vec3(static_cast<float>(std::sin(phi) * std::cos(theta)),
                                         static_cast<float>(std::cos(phi)),
                                         static_cast<float>(std::sin(phi) * std::sin(theta))));
    }
  }
  m.vertices.push_back(centre + glm::vec3(0, -r, 0));  // south pole
  const auto ring = [&](int i, int j) {
    return static_cast<std::uint32_t>(1 + (i - 1) * slices + ((j % slices) + slices) % slices);
  };
  const auto south = static_cast<std::uint32_t>(m.vertices.size() - 1);
  for (int j = 0; j < slices; ++j) m.triangles.emplace_back(0, ring(1, j + 1), ring(1, j));
  for (int i = 1; i + 1 < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      m.triangles.emplace_back(ring(i, j), ring(i, j + 1), ring(i + 1, j + 1));
      m.triangles.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i + 1, j));
    }
  for (int j = 0; j < slices; ++j)
    m.triangles.emplace_back(south, ring(stacks - 1, j), ring(stacks - 1, j + 1));
  m.object_names = {"sphere"};
  m.triangle_object.assign(m.triangles.size(), 0);
  return m;
}

// The cube [-h, h]^3 with each face an n x n grid of quads (two triangles each); grid
// vertices are shared across faces and edges, coordinates exact in float.
inline Mesh grid_cube(int n, float h) {
  Mesh m;
  m.source = "grid-cube";
  std::map<std::tuple<int, int, int>, std::uint32_t> ids;  // integer grid coordinates
  const auto vertex = [&](int x, int y, int z) {
    auto [it, added] = ids.try_emplace({x, y, z}, static_cast<std::uint32_t>(m.vertices.size()));
    if (added) {
      const float s = 2 * h / static_cast<float>(n);
      m.vertices.emplace_back(-h + s * static_cast<float>(x), -h + s * static_cast<float>(y),
                              -h + s * static_cast<float>(z));
    }
    return it->second;
  };
  // axis: the face's normal axis; side 0 or n; (u, v) the other two axes, ordered so
  // (u x v) points outward on side n.
  for (int axis = 0; axis < 3; ++axis)
    for (int side : {0, n}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          auto at = [&](int da, int db) {
            int c[3];
            c[axis] = side;
            c[u] = a + da;
            c[v] = b + db;
            return vertex(c[0], c[1], c[2]);
          };
          const std::uint32_t p00 = at(0, 0), p10 = at(1, 0), p11 = at(1, 1), p01 = at(0, 1);
          if (side == n) {
            m.triangles.emplace_back(p00, p10, p11);
            m.triangles.emplace_back(p00, p11, p01);
          } else {
            m.triangles.emplace_back(p00, p11, p10);
            m.triangles.emplace_back(p00, p01, p11);
          }
        }
    }
  m.object_names = {"cube"};
  m.triangle_object.assign(m.triangles.size(), 0);
  return m;
}

// One ray of the sweep: what it aims at and which triangles touch that point.
struct AimedRay {
  gpu::Ray ray;
  std::set<int> incident;  // triangles sharing the vertex or edge aimed at
  std::string what;
};

// Rays from outside at every vertex and every edge midpoint: the origin lies along the
// mean of the incident faces' normals, which for a convex mesh is in the normal cone at
// the point, so the segment to the point crosses no other part of the surface. The ray
// is o + t (p - o), so its hit must be at t ~ 1 on an incident triangle; a ray that
// slipped through a crack would hit the far side (t ~ 1 + diameter / distance) or miss.
inline std::vector<AimedRay> rays_at_vertices_and_edges(const Mesh& m, float distance) {
  std::vector<glm::vec3> face_normal(m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    face_normal[t] = geometric_normal(m, static_cast<std::uint32_t>(t));
  std::map<std::uint32_t, std::set<int>> at_vertex;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::set<int>> at_edge;
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = m.triangles[t][k], b = m.triangles[t][(k + 1) % 3];
      at_vertex[a].insert(static_cast<int>(t));
      at_edge[{std::min(a, b), std::max(a, b)}].insert(static_cast<int>(t));
    }
  std::vector<AimedRay> out;
  const auto aim = [&](glm::vec3 p, const std::set<int>& tris, std::string what) {
    glm::vec3 n(0);
    for (int t : tris) n += face_normal[static_cast<std::size_t>(t)];
    n = glm::normalize(n);
    const glm::vec3 o = p + distance * n;
    out.push_back({{glm::vec4(o, 0.0f), glm::vec4(p - o, INFINITY)}, tris, std::move(what)});
  };
  for (const auto& [v, tris] : at_vertex) aim(m.vertices[v], tris, "vertex " + std::to_string(v));
  for (const auto& [e, tris] : at_edge)
    aim(0.5f * (m.vertices[e.first] + m.vertices[e.second]), tris,
        "edge " + std::to_string(e.first) + "-" + std::to_string(e.second));
  return out;
}

// Axis-aligned rays through every grid vertex, grid-edge midpoint and quad centre (on
// the quad's diagonal edge) of each face of grid_cube(n, h), the cube's own edges and
// corners included: origin and direction are exact, so the ray passes exactly through the
// shared edge or vertex, the case a non-watertight test lets through. Hits must be at
// t = distance - h exactly.
inline std::vector<AimedRay> exact_rays_at_cube_grid(int n, float h, float distance) {
  std::vector<AimedRay> out;
  const float s = 2 * h / static_cast<float>(n);
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {-1.0f, 1.0f})
      for (int a = 0; a <= 2 * n; ++a)
        for (int b = 0; b <= 2 * n; ++b) {
          glm::vec3 o, d(0);
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          o[axis] = sign * distance;
          o[u] = -h + 0.5f * s * static_cast<float>(a);
          o[v] = -h + 0.5f * s * static_cast<float>(b);
          d[axis] = -sign;
          out.push_back({{glm::vec4(o, 0.0f), glm::vec4(d, INFINITY)},
                         {},
                         "axis " + std::to_string(axis) + " sign " + std::to_string(int(sign)) +
                             " grid " + std::to_string(a) + "," + std::to_string(b)});
        }
  return out;
}

}  // namespace vkpick::test

#endif  // VKPICK_TESTS_UNIT_WATERTIGHT_SUPPORT_H
