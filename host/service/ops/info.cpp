// info: version, scene, device, camera, roots, limits and counters (docs/service.md).
#include <chrono>

#include "cast/caster.h"
#include "service/ops/ops.h"
#include "service/service.h"
#include "version.h"

namespace vkpick::service {

using nlohmann::json;

Response InfoOp::submit(Accepted& a) {
  json body = a.service->info_json();
  body["id"] = a.id;
  return {std::move(body)};
}

json Service::info_json() const {
  const auto [scene, cam] = moment();
  const Mesh& mesh = scene->mesh;
  const DeviceStatus d = scene->worker.status();
  const Limits& l = options_.limits;
  json requests = json::object();
  for (std::size_t op = 0; op < kOps; ++op)
    requests[op_name(static_cast<Op>(op))] = by_op_[op].load();
  json errors = json::object();
  for (std::size_t c = 0; c < kErrorCodes; ++c)
    if (const auto n = by_error_[c].load(); n > 0) errors[code_name(static_cast<ErrorCode>(c))] = n;
  std::size_t objects = mesh.object_names.size();
  const Bounds& b = scene->bounds;
  // What --animation chose among the file's animations (an index, "all" for several
  // together, null for none or a mesh without animations): what the scene plays; a
  // reload keeps the choice.
  json animation = nullptr, animations = json::array();
  if (const auto& motion = scene->setup->motion) {
    const auto& all = motion->graph().animations;
    for (std::size_t i = 0; i < all.size(); ++i)
      animations.push_back({{"index", i}, {"name", all[i].name}, {"duration", all[i].duration}});
    animation = motion->animation_id();
  }
  return {{"version", VKPICK_VERSION},
          {"mesh_hash", scene->hash},
          {"device",
           {{"name", scene->worker.device_name()},
            {"backend", name_of(options_.backend)},
            {"accel", name_of(options_.accel)},
            {"lost", d.lost},
            {"scene_build_ms", d.scene_build_ms < 0 ? json(nullptr) : json(d.scene_build_ms)}}},
          {"mesh",
           {{"source", mesh.source},
            {"triangles", mesh.triangles.size()},
            {"objects", objects},
            {"hash", scene->hash},
            {"moves", scene->moves()},
            {"duration", scene->moves() ? json(scene->setup->motion->duration()) : json(nullptr)},
            {"bounds", {{"min", {b.lo.x, b.lo.y, b.lo.z}}, {"max", {b.hi.x, b.hi.y, b.hi.z}}}},
            {"animation", animation},
            {"animations", animations}}},
          {"camera", camera_to_json(*cam)},
          {"scene_root", options_.scene_root.empty() ? json(nullptr) : json(options_.scene_root)},
          {"reloads", {{"done", reloads_.load()}, {"failed", failed_reloads_.load()}}},
          {"out_root", options_.out_root.empty() ? json(nullptr) : json(options_.out_root)},
          {"limits",
           {{"max_request_bytes", l.max_request_bytes},
            {"max_rays", l.max_rays},
            {"max_connections", l.max_connections},
            {"max_pending", l.max_pending},
            {"request_timeout_ms", l.request_timeout.count()},
            {"batch_window_us", l.batch_window.count()},
            {"max_batch_rays", l.max_batch_rays}}},
          {"uptime_s", std::chrono::duration<double>(Clock::now() - started_).count()},
          {"counters",
           {{"requests", requests_.load()},
            {"responses", responses_.load()},
            {"by_op", requests},
            {"errors", errors},
            {"batches", d.batches},
            {"batched_requests", d.batched_jobs},
            {"largest_batch", d.largest_batch},
            {"dispatches", d.dispatches},
            {"rays", d.rays},
            {"frames", d.frames},
            {"images", images_.load()},
            {"image_cache_hits", image_cache_hits_.load()},
            {"queued", d.queued}}}};
}

}  // namespace vkpick::service
