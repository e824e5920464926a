// The one executor of each request (core/requests.h) over a Caster, for requests their
// validator passed: every front end casts through these, so a pick, a cast or a frame is
// run the same way wherever it came from. The engine splits large requests into device
// batches itself; the frame executor is tiled and streams to sinks (frames/frame_executor.h).
#ifndef VKPICK_HOST_EXECUTORS_H
#define VKPICK_HOST_EXECUTORS_H

#include <span>
#include <vector>

#include "core/caster.h"
#include "core/pick_output.h"
#include "core/requests.h"

namespace vkpick {

// Casts the request into hits (one per pixel or ray, in order; hits.size() must be at
// least the request's count). `view` is what validate(request, camera) returned.
void execute(Caster& caster, const gpu::View& view, const PickRequest& request,
             std::span<gpu::Hit> hits);
void execute(Caster& caster, const CastRequest& request, std::span<gpu::Hit> hits);

// A pick's answers: its hits joined with the pixel rays they were cast along.
std::vector<PickRecord> pick_records(const gpu::View& view, const PickRequest& request,
                                     std::span<const gpu::Hit> hits);

}  // namespace vkpick

#endif  // VKPICK_HOST_EXECUTORS_H
