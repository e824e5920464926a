// The one executor of each request (requests/requests.h) over a Caster, for requests their
// validator passed: every front end casts through these, so a pick, a cast or a frame is
// run the same way wherever it came from. The engine splits large requests into device
// batches itself; the frame executor is tiled and streams to sinks (frames/frame_executor.h).
#ifndef VKPICK_HOST_REQUESTS_EXECUTORS_H
#define VKPICK_HOST_REQUESTS_EXECUTORS_H

#include <cstdint>
#include <functional>
#include <span>
#include <unordered_map>
#include <vector>

#include "cast/caster.h"
#include "requests/pick_output.h"
#include "requests/requests.h"

namespace vkpick {

// Casts the request into hits (request.hits.query().slots per pixel or ray, in order;
// hits.size() must be at least the request's count times that). `view` is what
// validate(request, camera) returned.
void execute(Caster& caster, const gpu::View& view, const PickRequest& request,
             std::span<gpu::Hit> hits);
void execute(Caster& caster, const CastRequest& request, std::span<gpu::Hit> hits);

// A pick's answers: its hits joined with the pixel rays they were cast along.
std::vector<PickRecord> pick_records(const gpu::View& view, const PickRequest& request,
                                     std::span<const gpu::Hit> hits);

// A selection's answer (docs/conventions.md, "Selection"): the selected pixels, those that
// hit nothing, and the pixels of each object and each triangle seen, most pixels first
// (ties by ascending id, triangle index).
struct Selection {
  struct Object {
    std::uint32_t id;
    std::uint64_t pixels;
  };
  struct Triangle {
    std::uint32_t triangle, object;
    std::uint64_t pixels;
  };
  double time = 0.0;
  std::uint64_t pixels = 0, background = 0;
  std::vector<Object> objects;
  std::vector<Triangle> triangles;
  // Select-through: the cap of each pixel's list, and the pixels whose list it cut.
  bool through = false;
  std::uint32_t max_hits = 0;
  std::uint64_t truncated = 0;
};

// A selection's counts as its pixels arrive: each selected pixel adds what it sees, its
// nearest hit or (select-through) its list of hits.
struct SelectionCounts {
  void add(const gpu::Hit& hit) {
    ++pixels;
    if (hit.prim < 0) {
      ++background;
    } else {
      ++by_triangle[static_cast<std::uint32_t>(hit.prim)];
    }
  }
  // A pixel's list (ray_hits): each of its triangles and each of their objects counts the
  // pixel once, however many of the object's triangles the ray crosses; an empty list is
  // background. Objects are counted here, not summed from the triangles, for that reason.
  void add(const RayHits& list, std::span<const std::uint32_t> triangle_object);
  std::uint64_t pixels = 0, background = 0;
  std::unordered_map<std::uint32_t, std::uint64_t> by_triangle;
  // Lists only: pixels per object, and the pixels whose list max_hits cut.
  bool lists = false;
  std::unordered_map<std::uint32_t, std::uint64_t> by_object;
  std::uint64_t truncated = 0;
};

// The counts as a Selection: triangles joined with their objects (triangle_object, the
// mesh's), both sorted. Pure: a test gives it hand-made counts.
Selection sorted_selection(double time, const SelectionCounts& counts,
                           std::span<const std::uint32_t> triangle_object);

// At most this many hits of a selection are in flight at once, whatever its size.
inline constexpr std::uint32_t kSelectChunkPixels = std::uint32_t{1} << 20;

// Casts the selected pixels row by row (select_row_span, in chunks of at most chunk_pixels
// hits through Caster::query_frame: a select-through pixel takes max_hits + 1 of them),
// keeps a polygon's by in_polygon and counts them.
// `area` is what validate(request, camera) returned. after_chunk, when given, runs between
// chunks (before a cast once chunk_pixels have been cast since it last ran; never after the
// last cast): the service serves small requests there. It may throw to abandon the
// selection.
Selection execute(Caster& caster, const SelectArea& area, const SelectRequest& request,
                  std::span<const std::uint32_t> triangle_object,
                  const std::function<void()>& after_chunk = {},
                  std::uint32_t chunk_pixels = kSelectChunkPixels);

}  // namespace vkpick

#endif  // VKPICK_HOST_REQUESTS_EXECUTORS_H
