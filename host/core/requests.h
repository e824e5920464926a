// The request layer: what every front end (the `vkpick` commands, the service, later the
// Python package) asks of a Caster, defined once. A front end maps its input (options, JSON,
// NPY files) onto a request, checks it with the request's one validator (here) and runs it
// with the request's one executor (core/executors.h); it only words the errors and formats
// the answers. Nothing here knows CLI11, JSON, HTTP or the engine.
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
#include "shared/types.h"

namespace vkpick {

inline constexpr float kDefaultTmin = 0.0f;
inline constexpr float kDefaultTmax = std::numeric_limits<float>::infinity();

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
