// A scene graph as the engine's instances (vkp_scene_create_instanced): each glTF mesh
// with triangles stored once, in its own space, and one instance per node that uses it,
// placed by the node's world matrix. Instance and triangle numbers follow flatten()
// (scene_graph.h): visits in order, each visit's triangles from the running count, so the
// engine's answers are the flattened soup's, bit for bit (the engine rounds each world
// vertex as flatten does: glm's dmat4 * dvec4(v, 1), rounded once to float).
#ifndef VKPICK_HOST_SCENE_SCENE_INSTANCES_H
#define VKPICK_HOST_SCENE_SCENE_INSTANCES_H

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene_graph.h"
#include "shared/types.h"
#include "vkpick_engine.h"

namespace vkpick {

// When a glTF scene is cast as instances on the Vulkan BVH backend (VKPICK_INSTANCES):
//   auto    (the default) when its triangles move (moving instances cost a refit of the
//           top level, where a flat scene is built again for each time: docs/
//           benchmarks.md, "Instanced scenes"), and when the meshes repeat (the flattened
//           soup has at least twice the triangles of the meshes it places) and the soup
//           has at least kInstancingMinTriangles triangles: where one copy of each mesh
//           saves much device memory. Other static scenes are cast flattened, which casts
//           faster.
//   always  every glTF scene with triangles (moving or not);
//   never   none (a moving scene is flattened and uploaded anew for each time).
// Any other value is an InputError naming the variable.
enum class InstancingMode { automatic, always, never };
InstancingMode instancing_mode();
inline constexpr std::uint64_t kInstancingMinTriangles = std::uint64_t{4} << 20;

// Whether `graph` is cast as instances under `mode` (see InstancingMode); `moving`: an
// animation moves its triangles.
bool use_instances(const SceneGraph& graph, InstancingMode mode, bool moving);

// The meshes the instances name, by the engine's mesh index: the graph's meshes with
// triangles, in index order, their positions as the triangles' corners (w unused: the
// engine flags zero-area triangles on their world vertices).
std::vector<std::vector<gpu::Triangle>> instance_meshes(const SceneGraph& graph);

// One instance per visit whose mesh has triangles, in visit order: its mesh (as
// instance_meshes numbers them), its first triangle, and world[visit] as a row-major 3x4
// matrix (world from world_matrices; its bottom row is (0, 0, 0, 1) for glTF's transforms).
std::vector<VkpInstance> instance_placements(const SceneGraph& graph,
                                             const std::vector<glm::dmat4>& world);

}  // namespace vkpick

#endif  // VKPICK_HOST_SCENE_SCENE_INSTANCES_H
