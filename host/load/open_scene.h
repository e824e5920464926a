// Opening a scene as every front end does (the `vkpick` commands, the service, the Python
// package): a mesh spec, the animation chosen, and the camera (a file, a glTF camera node,
// a builtin scene's own, or the mesh's default camera).
#ifndef VKPICK_HOST_LOAD_OPEN_SCENE_H
#define VKPICK_HOST_LOAD_OPEN_SCENE_H

#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "scene/scene_setup.h"

namespace vkpick {

// Loads the mesh of `mesh_spec` ("builtin:NAME" or a mesh file) and the camera: the file
// camera_path when it is not empty, else the builtin scene's camera, else
// default_camera(mesh) of the mesh at time 0. A glTF file (or builtin:orbit) is read as a
// scene graph (load/gltf_scene.h) with the animations `animation` chosen by
// choose_animation ("" all where no two target the same node property, else the first
// with SceneSetup::animation_note; "all"; an index or a name; "none" the rest pose, which
// is the file's triangles as load_mesh flattens them). Any other mesh has no animations:
// an `animation` other than "", "all" or "none" is an InputError. Throws InputError.
//
// camera_path "gltf" or "gltf:NAME" is a camera of the glTF file (scene/gltf_camera.h),
// moved by the chosen animation, with the viewport `size` (default 640x480); `size` with a
// camera file is an InputError (the file gives its own).
//
// `origin` chooses the scene origin (place_mesh, scene/mesh.h; an animated scene's is
// chosen at time 0 and kept); the camera is read about it (a camera file's and a glTF
// camera's points in double, less the origin, rounded once to float).
SceneSetup open_scene(const std::string& mesh_spec, const std::string& camera_path,
                      const std::string& animation = "",
                      std::optional<glm::uvec2> size = std::nullopt,
                      const OriginChoice& origin = {});

// The mesh part of open_scene: the mesh, the animation and a builtin scene's camera (a mesh
// file's camera is left empty, camera_origin mesh_default), for front ends that cast
// arbitrary rays or only describe the mesh (vkpick cast, info).
SceneSetup open_mesh(const std::string& mesh_spec, const std::string& animation = "",
                     const OriginChoice& origin = {});

}  // namespace vkpick

#endif  // VKPICK_HOST_LOAD_OPEN_SCENE_H
