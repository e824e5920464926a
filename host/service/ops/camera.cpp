// camera: replaces the service's camera without reloading the mesh (docs/service.md).
#include <iostream>
#include <memory>
#include <string>

#include "service/ops/ops.h"
#include "service/service.h"

namespace vkpick::service {

using nlohmann::json;

Response CameraOp::submit(Accepted& a) {
  auto spec = std::make_shared<const CameraSpec>(std::move(camera));
  // A static camera that is degenerate (eye at the look-at point, up along the view) is so
  // at every time: refuse it here rather than on every pick.
  if (spec->is_static) {
    try {
      view_frame_at(*spec, 0.0);
    } catch (const InputError& e) {
      return a.error(ErrorCode::bad_request, e.what());
    }
  }
  a.service->set_camera(spec);
  std::cerr << "vkpick serve: camera replaced (" << spec->width << "x" << spec->height << ")\n";
  return {json{{"id", a.id}, {"camera", camera_to_json(*spec)}}};
}

}  // namespace vkpick::service
