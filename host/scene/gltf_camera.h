// `--camera gltf` and `--camera gltf:NAME`: a perspective camera of a glTF file (or of
// builtin:orbit's document), following its node's animation (docs/conventions.md,
// "Animated glTF").
//
// The camera node is the first node of the scene's traversal (depth first, pre-order)
// with a camera, or with gltf:NAME the first whose node name is NAME, else whose camera's
// name is NAME. At time tau, with W the node's world matrix under the chosen animation
// (scene/scene_graph.h, in double):
//   eye = W (0, 0, 0, 1), forward = W (0, 0, -1, 0), up = W (0, 1, 0, 0), at = eye + forward,
// and the view frame is made from eye, at and up as for a static camera file (each rounded
// once to float). The projection: fovy_deg = yfov * 180 / pi, near = znear, far = zfar, the
// viewport --size WxH (default 640x480; the file's aspectRatio is not used: the aspect is
// the viewport's). So the camera equals the camera file {"eye", "at", "up", "fovy_deg",
// "near", "far", "width", "height"} of its pose at that time.
//
// Refused (InputError naming the file and the camera): orthographic cameras, a camera
// without zfar (an infinite far plane: give a camera file with a finite far instead), a
// file without cameras or without one of that name, a mesh that is not a glTF file.
// For `vkpick frames` the camera's duration is the chosen animation's (0, one frame,
// without one).
#ifndef VKPICK_HOST_SCENE_GLTF_CAMERA_H
#define VKPICK_HOST_SCENE_GLTF_CAMERA_H

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "scene/camera.h"
#include "scene/scene_graph.h"

namespace vkpick {

inline constexpr std::string_view kGltfCameraSpec = "gltf";

// Whether a --camera value names a glTF camera: "gltf" or "gltf:NAME".
bool is_gltf_camera_spec(const std::string& spec);

// The camera `spec` names in the graph, moved by `motion`'s animation (null or without an
// animation: the rest pose), about the scene origin `origin` (its world eye and look-at
// point less the origin, in double, rounded once to float at each time). Throws InputError.
CameraSpec gltf_camera(const std::shared_ptr<const SceneGraph>& graph,
                       const std::shared_ptr<const AnimatedScene>& motion, const std::string& spec,
                       std::uint32_t width, std::uint32_t height,
                       const glm::dvec3& origin = glm::dvec3(0.0));

}  // namespace vkpick

#endif  // VKPICK_HOST_SCENE_GLTF_CAMERA_H
