// The camera: its JSON schema (a camera file is read by load/camera_file.h), the animated
// view frame at a time tau, and the gpu::View the shaders and the CPU reference cast rays
// from.
//
// Animation (o0, o1 eye; a0, a1 look-at; duration s > 0; up u): at tau in [0, s],
//   lam = tau / s, o_ec = (1 - lam) o0 + lam o1, a = (1 - lam) a0 + lam a1, n = o_ec - a,
//   z = n / |n|, x = (u x n) / |u x n|, y = z x x,
// and the view matrix has rows x, y, z and translation -(x.o_ec, y.o_ec, z.o_ec), which is
// glm::lookAtRH(o_ec, a, u). The camera looks along -z.
//
// Camera file:
//   {"o0":[x,y,z], "o1":[..], "a0":[..], "a1":[..], "duration":s, "up":[0,1,0],
//    "width":W, "height":H,
//    and either "frustum":{"l":..,"r":..,"b":..,"t":..,"n":..,"f":..}
//    or "fovy_deg":D, "near":N, "far":F}
// A static camera gives "eye" and "at" instead of o0/o1/a0/a1; its "duration" is
// optional and every finite time is valid for it. Unknown keys are errors.
#ifndef VKPICK_HOST_SCENE_CAMERA_H
#define VKPICK_HOST_SCENE_CAMERA_H

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "scene/mesh.h"
#include "shared/types.h"

namespace vkpick {

// Largest viewport accepted: each side, and in total.
inline constexpr std::uint32_t kMaxViewportSide = 32768;
inline constexpr std::uint64_t kMaxViewportPixels = std::uint64_t{1} << 28;

// The view volume as glFrustum takes it: l < r, b < t on the near plane, 0 < n < f.
struct Frustum {
  float l, r, b, t, n, f;
};

// A camera whose eye, look-at point and up vector come from elsewhere at each time (a
// glTF camera node: scene/gltf_camera.h), in double; the view frame at tau is then made
// from them as from a static camera's eye, at and up (each rounded once to float).
struct CameraPose {
  glm::dvec3 eye, at, up;
};
class CameraMotion {
 public:
  virtual ~CameraMotion() = default;
  virtual CameraPose pose_at(double tau) const = 0;
  // What camera_to_json writes for it (with width, height and duration beside).
  virtual nlohmann::json describe() const = 0;
};

struct CameraSpec {
  // The scene origin (scene/mesh.h): o0, o1, a0, a1 are float offsets from it (a glTF
  // camera's pose, in world coordinates, less it), up a direction.
  glm::dvec3 origin{0.0};
  glm::vec3 o0{}, o1{}, a0{}, a1{}, up{0, 1, 0};
  double duration = 0;     // s > 0; 0 for a static camera given without one
  bool is_static = false;  // given as "eye" / "at": o0 == o1, a0 == a1
  std::uint32_t width = 0, height = 0;
  Frustum frustum{};  // always filled; computed from fovy_deg when that was given
  std::optional<double> fovy_deg;
  nlohmann::json source;  // the camera as given
  // Set for a camera from a glTF file: is_static is true (any finite time is valid; the
  // animation holds its ends), o0/a0/up are its pose at time 0, and duration is the
  // animation's (for `vkpick frames`).
  std::shared_ptr<const CameraMotion> motion;
};

// Validates a camera given as JSON. name names it in error messages (a file name). The
// points (eye, at, o0, o1, a0, a1) are world coordinates, read in double and stored as
// float offsets from the scene origin `origin` (each rounded once; one that is not a
// finite float is an InputError). Throws InputError.
CameraSpec parse_camera(const nlohmann::json& j, const std::string& name,
                        const glm::dvec3& origin = glm::dvec3(0.0));

// The camera at one time, computed in float as the GPU sees it.
struct ViewFrame {
  double tau;
  glm::vec3 eye, at, x, y, z;
  glm::mat4 view;  // world -> eye, equal to glm::lookAtRH(eye, at, up)
};

// The frame at time tau. Throws InputError naming tau when tau is outside [0, duration]
// (or not finite), when the eye meets the look-at point, or when up is parallel to the
// view direction. A static camera accepts any finite tau.
ViewFrame view_frame_at(const CameraSpec& camera, double tau);

// The uniform the pick shader reads.
gpu::View make_gpu_view(const ViewFrame& frame, const CameraSpec& camera);

// The camera in the file schema (static cameras as eye/at, fovy cameras as fovy_deg/near/
// far), for output files; parse_camera reads it back to the same CameraSpec values. Its
// points are world coordinates (point_json, base/json_text.h: origin + offset in double). A
// camera with a motion (a glTF camera) is written {"gltf_camera": motion->describe(),
// "width", "height", "duration", "fovy_deg", "near", "far"}, which parse_camera refuses
// (frames.json records it; merge-manifests reads only its size and duration).
nlohmann::json camera_to_json(const CameraSpec& camera);

// The default camera of a mesh, for a mesh given without a camera (docs/conventions.md,
// "Default camera"). From the box (lo, hi) of mesh_bounds, in double:
//   c = (lo + hi) / 2, r = |hi - lo| / 2 (the sphere around the box), raised to
//   kDefaultCameraMinRadius * max(1, |c.x|, |c.y|, |c.z|) when smaller (a mesh that is one
//   point, or too small to resolve in float where it lies),
//   d = 2 r = r / sin(fovy / 2) with fovy = 60 degrees (the sphere fits the vertical field
//   of view, and the wider 4:3 horizontal one),
// a static camera: eye = c + (0, 0, d) (looking along -z from +z), at = c, up = (0, 1, 0),
// 640x480, fovy_deg 60, near = (d - r) / 2, far = 2 (d + r), each rounded once to float.
// It is made as a camera file and read by parse_camera, so camera_to_json prints a file
// that reads back to the same camera. Throws InputError when the mesh is too large for a
// camera in float (eye or far overflows, or d is beyond about 1.8e19, where the view frame
// overflows), or when the mesh has no triangles.
inline constexpr std::uint32_t kDefaultCameraWidth = 640, kDefaultCameraHeight = 480;
inline constexpr double kDefaultCameraFovyDeg = 60.0;
inline constexpr double kDefaultCameraMinRadius = 1e-4;
CameraSpec default_camera(const Mesh& mesh);

// The camera in one line ("static, eye (x, y, z), at (..), fovy 60, 640x480, near N,
// far F"), for the message saying that default_camera is used.
std::string describe_default_camera(const CameraSpec& camera);

}  // namespace vkpick

#endif  // VKPICK_HOST_SCENE_CAMERA_H
