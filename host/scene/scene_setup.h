// A scene as every front end holds it once opened (load/open_scene.h opens one): its mesh,
// the camera its pick and frame requests are validated against, and, for a moving or
// instanced scene, the animation and the scene graph.
#ifndef VKPICK_HOST_SCENE_SCENE_SETUP_H
#define VKPICK_HOST_SCENE_SCENE_SETUP_H

#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "scene/camera.h"
#include "scene/mesh.h"
#include "scene/scene_graph.h"

namespace vkpick {

struct SceneSetup {
  enum class CameraOrigin {
    given,         // the camera the front end gave (a camera file)
    builtin,       // a builtin scene's own camera (load/builtin_scenes.h)
    mesh_default,  // default_camera(mesh) (camera.h): a mesh file given without a camera
  };
  Mesh mesh;  // a moving scene's at time 0; mesh.origin is the scene origin
  CameraSpec camera;
  CameraOrigin camera_origin = CameraOrigin::given;
  // The animated scene when an animation is chosen (a glTF file with animations, or
  // builtin:orbit), else null: the scene is `mesh` at every time.
  std::shared_ptr<const AnimatedScene> motion;
  // The scene graph of a glTF file or builtin:orbit (animations, cameras), else null;
  // open_scene keeps it only with an animation chosen or when instanced().
  std::shared_ptr<const SceneGraph> graph;
  // The default --animation's note where it plays the first animation rather than all
  // (AnimationChoice::note): each front end prints it once, on stderr.
  std::string animation_note;

  // Whether the triangles depend on the time (AnimatedScene::moves).
  bool moves() const { return motion && motion->moves(); }
  // Whether the Vulkan BVH backend casts the scene as instances of its meshes (a
  // two-level BVH, scene/scene_instances.h: use_instances under VKPICK_INSTANCES, for a
  // scene whose origin is (0, 0, 0)); `graph` is kept for it.
  bool instanced() const;
  // Drops `graph` where nothing needs its local meshes: the scene does not move and is
  // not instanced() (a glTF camera made from it keeps its own reference).
  void drop_unneeded_graph();
  // Each visit of `graph` and its world matrix at tau (instanced scenes only).
  std::vector<glm::dmat4> world_at(double tau) const;
  // The triangles at time tau: `mesh` for a static scene, else motion->mesh_at(tau).
  Mesh mesh_at(double tau) const;
  // `camera` with the clock a run of frames of this scene follows: a moving scene seen by
  // a static camera is animated for as long as its animation lasts (a camera's own
  // duration, when it has one, is the clock's range).
  CameraSpec frames_camera(CameraSpec camera) const;
};

}  // namespace vkpick

#endif  // VKPICK_HOST_SCENE_SCENE_SETUP_H
