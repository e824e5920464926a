#include "load/open_scene.h"

#include <memory>

#include "base/errors.h"
#include "load/builtin_scenes.h"
#include "load/camera_file.h"
#include "load/gltf_scene.h"
#include "load/load_mesh.h"
#include "scene/gltf_camera.h"

namespace vkpick {

SceneSetup open_mesh(const std::string& mesh_spec, const std::string& animation,
                     const OriginChoice& origin) {
  SceneSetup scene;
  std::shared_ptr<const SceneGraph> graph;
  if (is_builtin_spec(mesh_spec)) {
    BuiltinScene builtin = make_builtin(mesh_spec);
    scene.mesh = std::move(builtin.mesh);
    scene.camera = std::move(builtin.camera);
    scene.camera_origin = SceneSetup::CameraOrigin::builtin;
    graph = std::move(builtin.graph);
  } else {
    if (is_gltf_path(mesh_spec)) {
      graph = std::make_shared<const SceneGraph>(load_gltf_scene(mesh_spec));
    } else {
      scene.mesh = load_mesh(mesh_spec);
      place_mesh(scene.mesh, origin);
    }
    scene.camera_origin = SceneSetup::CameraOrigin::mesh_default;
  }
  if (graph) {
    AnimationChoice chosen = choose_animation(*graph, animation);
    scene.animation_note = std::move(chosen.note);
    if (!chosen.indices.empty()) {
      // The origin is chosen on the scene at time 0 and kept for every time.
      const AnimatedScene at_rest(graph, chosen.indices);
      scene.mesh = flatten(*graph, at_rest.pose(0.0), origin);
      scene.motion = std::make_shared<const AnimatedScene>(graph, std::move(chosen.indices),
                                                           scene.mesh.origin);
    } else if (scene.camera_origin != SceneSetup::CameraOrigin::builtin) {
      scene.mesh = flatten(*graph, rest_pose(*graph), origin);
    } else {
      place_mesh(scene.mesh, origin);  // a builtin's mesh is the rest pose already
    }
    scene.graph = std::move(graph);
  } else if (!animation.empty() && animation != "none" && animation != "all") {
    throw InputError(
        mesh_spec + ": --animation " + printable(animation) +
        ": the mesh has no animations (only glTF files and builtin:orbit animate; all and none "
        "apply to any mesh)");
  } else if (scene.camera_origin == SceneSetup::CameraOrigin::builtin) {
    place_mesh(scene.mesh, origin);
  }
  // A builtin scene's camera, read again about the scene's origin.
  if (scene.camera_origin == SceneSetup::CameraOrigin::builtin &&
      scene.mesh.origin != glm::dvec3(0.0))
    scene.camera = parse_camera(scene.camera.source, mesh_spec, scene.mesh.origin);
  return scene;
}

SceneSetup open_scene(const std::string& mesh_spec, const std::string& camera_path,
                      const std::string& animation, std::optional<glm::uvec2> size,
                      const OriginChoice& origin) {
  SceneSetup scene = open_mesh(mesh_spec, animation, origin);
  if (size && !is_gltf_camera_spec(camera_path))
    throw InputError(
        "--size applies to --camera gltf only (a camera file, a builtin scene's camera "
        "and the default camera give their own width and height)");
  if (is_gltf_camera_spec(camera_path)) {
    const glm::uvec2 wh = size.value_or(glm::uvec2(kDefaultCameraWidth, kDefaultCameraHeight));
    scene.camera =
        gltf_camera(scene.graph, scene.motion, camera_path, wh.x, wh.y, scene.mesh.origin);
    scene.camera_origin = SceneSetup::CameraOrigin::given;
  } else if (!camera_path.empty()) {
    scene.camera = load_camera_file(camera_path, scene.mesh.origin);
    scene.camera_origin = SceneSetup::CameraOrigin::given;
  } else if (scene.camera_origin == SceneSetup::CameraOrigin::mesh_default) {
    scene.camera = default_camera(scene.mesh);
  }
  scene.drop_unneeded_graph();
  return scene;
}

}  // namespace vkpick
