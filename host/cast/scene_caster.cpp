#include "cast/scene_caster.h"

#include "scene/scene_instances.h"
#include "scene/scene_setup.h"

namespace vkpick {

std::unique_ptr<Caster> make_scene_caster(Backend backend, const DeviceChoice& device, Accel accel,
                                          const SceneSetup& scene, double tau, const Mesh& mesh) {
  if (!scene.instanced()) return make_caster(backend, device, to_gpu_triangles(mesh), accel);
  return make_instanced_caster(backend, device, instance_meshes(*scene.graph),
                               instance_placements(*scene.graph, scene.world_at(tau)), mesh, accel);
}

void move_scene_to(Caster& caster, const SceneSetup& scene, double tau, const Mesh& mesh) {
  if (!scene.instanced()) return caster.replace_triangles(to_gpu_triangles(mesh));
  caster.move_to(instance_placements(*scene.graph, scene.world_at(tau)), mesh);
}

}  // namespace vkpick
