// select: the objects and triangles seen in a pixel rectangle or polygon (docs/service.md).
#include "requests/executors.h"
#include "requests/pick_output.h"
#include "service/device_worker.h"
#include "service/ops/ops.h"
#include "service/service.h"

namespace vkpick::service {

using nlohmann::json;

Submitted SelectOp::submit(Accepted& a) {
  const Service::Moment now = a.service->moment();
  a.scene = now.scene;
  SelectJob work;
  try {
    work.area = validate(request, *now.camera);
  } catch (const RegionOutsideViewport& e) {
    return a.error(ErrorCode::out_of_viewport, e.what());
  } catch (const InputError& e) {
    return a.error(ErrorCode::bad_request, e.what());
  }
  DeviceJob job;
  job.scene_time = request.time;
  mesh = a.scene->mesh_at(request.time);
  work.select = std::move(request);                      // the answer needs only the selection
  work.triangle_object = a.scene->mesh.triangle_object;  // the job's scene outlives it
  job.work = std::move(work);
  job.deadline = a.deadline;
  return job;
}

Response SelectOp::answer(const Accepted& a, DeviceResult r) const {
  json body = selection_to_json(*mesh, std::get<Selection>(r.value));
  body["id"] = a.id;
  body["mesh_hash"] = a.scene->hash;
  return {std::move(body)};
}

}  // namespace vkpick::service
