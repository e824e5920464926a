#include "core/executors.h"

#include <stdexcept>

namespace vkpick {

namespace {

void check_room(std::size_t inputs, std::size_t hits) {
  if (hits < inputs) throw std::logic_error("execute: hit span too small");
}

}  // namespace

void execute(Caster& caster, const gpu::View& view, const PickRequest& request,
             std::span<gpu::Hit> hits) {
  check_room(request.pixels.size(), hits.size());
  caster.cast_pixels(view, request.pixels, hits);
}

void execute(Caster& caster, const CastRequest& request, std::span<gpu::Hit> hits) {
  check_room(request.rays.size(), hits.size());
  caster.cast_rays(request.rays, hits);
}

std::vector<PickRecord> pick_records(const gpu::View& view, const PickRequest& request,
                                     std::span<const gpu::Hit> hits) {
  std::vector<PickRecord> records;
  records.reserve(request.pixels.size());
  for (std::size_t i = 0; i < request.pixels.size(); ++i)
    records.push_back(make_pick_record(view, request.pixels[i], request.time, hits[i]));
  return records;
}

}  // namespace vkpick
