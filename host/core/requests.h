// The request layer: what every front end (the `vkpick` commands, the service, later the
// Python package) asks of a Caster, defined once. A front end maps its input (options, JSON,
// NPY files) onto a request, checks it with the request's one validator (here) and runs it
// with the request's one executor (core/executors.h); it only words the errors and formats
// the answers. Nothing here knows CLI11, JSON, HTTP or the engine. The scene the requests
// run on is opened here too (open_scene: the mesh, and the camera when none is given).
//
// A ray is o + t d with t in units of |d| (d need not be unit, as in Open3D and Embree);
// a hit counts for tmin <= t <= tmax and t > 0. tmin defaults to 0 and tmax to +inf.
//
// A frame request's executor is tiled and streams to sinks: frames/frame_executor.h.
#ifndef VKPICK_HOST_REQUESTS_H
#define VKPICK_HOST_REQUESTS_H

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/errors.h"
#include "core/mesh.h"
#include "shared/types.h"

namespace vkpick {

inline constexpr float kDefaultTmin = 0.0f;
inline constexpr float kDefaultTmax = std::numeric_limits<float>::infinity();

// A scene as every front end opens it: the mesh and the camera its pick and frame requests
// are validated against.
struct SceneSetup {
  enum class CameraOrigin {
    given,         // the camera the front end gave (a camera file)
    builtin,       // a builtin scene's own camera (builtin_scenes.h)
    mesh_default,  // default_camera(mesh) (camera.h): a mesh file given without a camera
  };
  Mesh mesh;
  CameraSpec camera;
  CameraOrigin camera_origin = CameraOrigin::given;
};

// Loads the mesh of `mesh_spec` ("builtin:NAME" or a mesh file, as load_mesh) and the
// camera: the file camera_path when it is not empty, else the builtin scene's camera,
// else default_camera(mesh). Throws InputError.
SceneSetup open_scene(const std::string& mesh_spec, const std::string& camera_path);

// The nearest hit under pixels of the camera's viewport at time `time`.
struct PickRequest {
  double time = 0.0;               // tau in [0, duration] (any finite time for a static camera)
  std::vector<glm::uvec2> pixels;  // (0, 0) is the top-left
};

// The nearest hit of arbitrary rays.
struct CastRequest {
  std::vector<gpu::Ray> rays;  // as made by make_ray
};

// The nearest hit under every pixel of the camera's viewport at time `time`.
struct FrameRequest {
  double time = 0.0;
};

// A ray as users give it, packed as the backends take it (tmin in origin.w, tmax in
// direction.w). Unchecked: validate() checks a cast's rays.
gpu::Ray make_ray(glm::vec3 origin, glm::vec3 direction, float tmin = kDefaultTmin,
                  float tmax = kDefaultTmax);

// The failure of a pick's pixel check, kept structured so each front end words it its
// own way; what() is the command line's wording, "pixel (x, y) is outside the WxH viewport".
struct PixelOutsideViewport : InputError {
  PixelOutsideViewport(std::size_t index, glm::uvec2 pixel, glm::uvec2 viewport);
  // "<name> (x, y) is outside the WxH viewport".
  std::string worded(const std::string& name) const;
  std::size_t index;  // into PickRequest::pixels
  glm::uvec2 pixel, viewport;
};

// The validators. Each throws InputError naming the problem, or returns what the executor
// needs.
//   pick:  the time and the camera at that time (view_frame_at: time outside the animation,
//          eye on the look-at point, up along the view), then every pixel inside the
//          viewport (PixelOutsideViewport for the first that is not). Returns the view.
//   cast:  every ray's origin and direction finite, the direction non-zero, tmin and tmax
//          not NaN and tmin <= tmax; the message names the first bad ray ("ray I: ...").
//   frame: the time and the camera at that time, as for a pick. Returns the view.
gpu::View validate(const PickRequest& request, const CameraSpec& camera);
void validate(const CastRequest& request);
gpu::View validate(const FrameRequest& request, const CameraSpec& camera);

}  // namespace vkpick

#endif  // VKPICK_HOST_REQUESTS_H
