#include "scene/scene_instances.h"

#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "base/errors.h"

namespace vkpick {
namespace {

bool instanced(const LocalMesh& m) {
  return m.read && m.has_triangles;
}

}  // namespace

InstancingMode instancing_mode() {
  const char* v = std::getenv("VKPICK_INSTANCES");
  if (!v || !*v || std::string_view(v) == "auto") return InstancingMode::automatic;
  if (std::string_view(v) == "always") return InstancingMode::always;
  if (std::string_view(v) == "never") return InstancingMode::never;
  throw InputError("VKPICK_INSTANCES=" + printable(v) + ": expected auto, always or never");
}

bool use_instances(const SceneGraph& graph, InstancingMode mode, bool moving) {
  std::uint64_t unique = 0;
  for (const LocalMesh& m : graph.meshes)
    if (instanced(m)) unique += m.triangles.size();
  if (unique == 0 || mode == InstancingMode::never) return false;
  if (mode == InstancingMode::always || moving) return true;
  return graph.triangle_total >= 2 * unique && graph.triangle_total >= kInstancingMinTriangles;
}

std::vector<std::vector<gpu::Triangle>> instance_meshes(const SceneGraph& graph) {
  std::vector<std::vector<gpu::Triangle>> out;
  for (const LocalMesh& m : graph.meshes) {
    if (!instanced(m)) continue;
    std::vector<gpu::Triangle>& tris = out.emplace_back();
    tris.reserve(m.triangles.size());
    for (const glm::uvec3& t : m.triangles) {
      const glm::vec3 &a = m.positions[t.x], &b = m.positions[t.y], &c = m.positions[t.z];
      gpu::Triangle g{};
      g.v0 = {a.x, a.y, a.z, 1.0f};
      g.v1 = {b.x, b.y, b.z, 0.0f};
      g.v2 = {c.x, c.y, c.z, 0.0f};
      tris.push_back(g);
    }
  }
  return out;
}

std::vector<VkpInstance> instance_placements(const SceneGraph& graph,
                                             const std::vector<glm::dmat4>& world) {
  // The engine's index of each graph mesh (instance_meshes' order).
  std::vector<std::uint32_t> engine_mesh(graph.meshes.size(), 0);
  std::uint32_t next = 0;
  for (std::size_t i = 0; i < graph.meshes.size(); ++i)
    if (instanced(graph.meshes[i])) engine_mesh[i] = next++;
  std::vector<VkpInstance> out;
  std::uint32_t first = 0;
  for (std::size_t vi = 0; vi < graph.visits.size(); ++vi) {
    const int mesh = graph.nodes[graph.visits[vi].node].mesh;
    if (mesh < 0 || !instanced(graph.meshes[static_cast<std::size_t>(mesh)])) continue;
    const LocalMesh& local = graph.meshes[static_cast<std::size_t>(mesh)];
    VkpInstance inst{};
    inst.mesh = engine_mesh[static_cast<std::size_t>(mesh)];
    inst.first_triangle = first;
    const glm::dmat4& m = world[vi];  // column-major: m[column][row]
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) inst.world[4 * r + c] = m[c][r];
    out.push_back(inst);
    first += static_cast<std::uint32_t>(local.triangles.size());
  }
  return out;
}

}  // namespace vkpick
