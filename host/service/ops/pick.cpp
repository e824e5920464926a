// pick: the hits under pixels of the current camera at a time (docs/service.md).
#include <string>

#include "requests/executors.h"
#include "requests/pick_output.h"
#include "service/device_worker.h"
#include "service/ops/ops.h"
#include "service/service.h"

namespace vkpick::service {

using nlohmann::json;

Submitted PickOp::submit(Accepted& a) {
  const Service::Moment now = a.service->moment();
  a.scene = now.scene;
  try {
    view = validate(request, *now.camera);
  } catch (const PixelOutsideViewport& e) {
    return a.error(ErrorCode::out_of_viewport, e.worded("pixels[" + std::to_string(e.index) + "]"));
  } catch (const InputError& e) {
    return a.error(ErrorCode::bad_request, e.what());
  }
  DeviceJob job;
  job.work = PixelsJob{view, request};
  job.deadline = a.deadline;
  job.scene_time = request.time;
  mesh = a.scene->mesh_at(request.time);
  return job;
}

// Each hit as the line `vkpick pick` prints for the same pixel and time.
Response PickOp::answer(const Accepted& a, DeviceResult r) const {
  json hits = json::array();
  for (const PickRecord& rec :
       pick_records(view, request, std::get<std::vector<gpu::Hit>>(r.value)))
    hits.push_back(pick_to_json(*mesh, rec));
  return {json{{"id", a.id}, {"mesh_hash", a.scene->hash}, {"hits", std::move(hits)}}};
}

}  // namespace vkpick::service
