#include "scene/scene_setup.h"

#include "scene/scene_instances.h"

namespace vkpick {

Mesh SceneSetup::mesh_at(double tau) const {
  return moves() ? motion->mesh_at(tau) : mesh;
}

CameraSpec SceneSetup::frames_camera(CameraSpec c) const {
  if (moves() && c.is_static && !(c.duration > 0)) c.duration = motion->duration();
  return c;
}

void SceneSetup::drop_unneeded_graph() {
  if (!motion && !instanced()) graph.reset();
}

bool SceneSetup::instanced() const {
  // The instances' world matrices are the file's, about the world origin: a scene with
  // another origin is cast as its flattened triangles.
  return graph && mesh.origin == glm::dvec3(0.0) &&
         use_instances(*graph, instancing_mode(), moves());
}

std::vector<glm::dmat4> SceneSetup::world_at(double tau) const {
  if (moves()) return motion->world_at(tau);
  return world_matrices(*graph, motion ? motion->pose(tau) : rest_pose(*graph));
}

}  // namespace vkpick
