// cast: the hits of arbitrary rays, at a time of a moving scene (docs/service.md).
#include <span>

#include "requests/pick_output.h"
#include "service/device_worker.h"
#include "service/ops/ops.h"
#include "service/service.h"

namespace vkpick::service {

using nlohmann::json;

namespace {

// A pick hit object without the pixel-only fields: what a cast ray answers. It comes from
// the same code as `vkpick pick`'s lines, so the two never disagree on a field: a list
// adds hits (and truncated), an any-hit query answers only hit. `slots` are the ray's
// query().slots hits.
json ray_hit_json(const Mesh& mesh, const HitsSpec& spec, std::span<const gpu::Hit> slots) {
  PickRecord rec{};
  rec.hit = slots[0];
  rec.mode = spec.mode;
  if (spec.lists()) {
    const RayHits list = ray_hits(spec, slots);
    rec.hits.assign(list.hits.begin(), list.hits.end());
    rec.truncated = list.truncated;
  }
  json j = pick_to_json(mesh, rec);
  j.erase("pixel");
  j.erase("time");
  j.erase("ray");
  return j;
}

}  // namespace

Submitted CastOp::submit(Accepted& a) {
  DeviceJob job;
  job.scene_time = time;
  mesh = a.scene->mesh_at(time);
  RaysJob rays;
  rays.cast.rays = std::move(request.rays);  // the answer needs only request.hits
  rays.cast.hits = request.hits;
  job.work = std::move(rays);
  job.deadline = a.deadline;
  return job;
}

Response CastOp::answer(const Accepted& a, DeviceResult r) const {
  const std::vector<gpu::Hit>& all = std::get<std::vector<gpu::Hit>>(r.value);
  const std::size_t slots = request.hits.query().slots;
  json hits = json::array();
  for (std::size_t i = 0; i + slots <= all.size(); i += slots)
    hits.push_back(
        ray_hit_json(*mesh, request.hits, std::span<const gpu::Hit>(all).subspan(i, slots)));
  return {json{{"id", a.id}, {"mesh_hash", a.scene->hash}, {"hits", std::move(hits)}}};
}

}  // namespace vkpick::service
