// A scene graph as the engine's instances (vkp_scene_create_instanced): each glTF mesh
// with triangles stored once, in its own space, and one instance per node that uses it,
// placed by the node's world matrix. Instance and triangle numbers follow flatten()
// (scene_graph.h): visits in order, each visit's triangles from the running count, so the
// engine's answers are the flattened soup's, bit for bit (the engine rounds each world
// vertex as flatten does: glm's dmat4 * dvec4(v, 1), rounded once to float).
#ifndef VKPICK_HOST_CORE_SCENE_INSTANCES_H
#define VKPICK_HOST_CORE_SCENE_INSTANCES_H

#include <vector>

#include <glm/glm.hpp>

#include "core/scene_graph.h"
#include "shared/types.h"
#include "vkpick_engine.h"

namespace vkpick {

// Whether a static scene is cast as instances: when its meshes are repeated enough that
// the flattened soup has at least twice the triangles of the meshes it places (a mesh
// used by two nodes or more). A moving scene always is (its meshes stay on the device).
bool instancing_saves_memory(const SceneGraph& graph);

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

#endif  // VKPICK_HOST_CORE_SCENE_INSTANCES_H
