// A caster for a scene that may move (SceneSetup), and moving it: what every front end
// that casts a moving scene at its requests' times shares (the CLI, the Python package).
#ifndef VKPICK_HOST_CAST_SCENE_CASTER_H
#define VKPICK_HOST_CAST_SCENE_CASTER_H

#include <memory>

#include "cast/caster.h"
#include "scene/mesh.h"
#include "scene/scene_setup.h"

namespace vkpick {

// Starts `backend` on the scene at time tau, `mesh` being its triangles then
// (scene.mesh_at(tau)). A scene that is instanced() is cast as instances of its meshes
// (make_instanced_caster: the meshes go to the device once, move_scene_to moves them);
// any other as `mesh`.
std::unique_ptr<Caster> make_scene_caster(Backend backend, const DeviceChoice& device, Accel accel,
                                          const SceneSetup& scene, double tau, const Mesh& mesh);

// Moves a caster that make_scene_caster made to the scene at time tau (`mesh` its
// triangles then): the instances' matrices, or the triangles uploaded again.
void move_scene_to(Caster& caster, const SceneSetup& scene, double tau, const Mesh& mesh);

}  // namespace vkpick

#endif  // VKPICK_HOST_CAST_SCENE_CASTER_H
