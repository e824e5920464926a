#include "requests/executors.h"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace vkpick {

namespace {

void check_room(std::size_t inputs, std::size_t hits) {
  if (hits < inputs) throw std::logic_error("execute: hit span too small");
}

}  // namespace

void execute(Caster& caster, const gpu::View& view, const PickRequest& request,
             std::span<gpu::Hit> hits) {
  const Query query = request.hits.query();
  check_room(request.pixels.size() * query.slots, hits.size());
  caster.query_pixels(query, view, request.pixels, hits.first(request.pixels.size() * query.slots));
}

void execute(Caster& caster, const CastRequest& request, std::span<gpu::Hit> hits) {
  const Query query = request.hits.query();
  check_room(request.rays.size() * query.slots, hits.size());
  caster.query_rays(query, request.rays, hits.first(request.rays.size() * query.slots));
}

std::vector<PickRecord> pick_records(const gpu::View& view, const PickRequest& request,
                                     std::span<const gpu::Hit> hits) {
  const std::size_t slots = request.hits.query().slots;
  std::vector<PickRecord> records;
  records.reserve(request.pixels.size());
  for (std::size_t i = 0; i < request.pixels.size(); ++i) {
    const std::span<const gpu::Hit> mine = hits.subspan(i * slots, slots);
    PickRecord rec = make_pick_record(view, request.pixels[i], request.time, mine[0]);
    rec.mode = request.hits.mode;
    if (request.hits.lists()) {
      const RayHits list = ray_hits(request.hits, mine);
      rec.hits.assign(list.hits.begin(), list.hits.end());
      rec.truncated = list.truncated;
    }
    records.push_back(std::move(rec));
  }
  return records;
}

void SelectionCounts::add(const RayHits& list, std::span<const std::uint32_t> triangle_object) {
  lists = true;
  ++pixels;
  if (list.truncated) ++truncated;
  if (list.hits.empty()) {
    ++background;
    return;
  }
  // A ray meets a triangle's plane once, so a list names each triangle at most once; an
  // object, though, comes once per crossing (a closed one twice), hence `seen`.
  std::uint32_t seen_small[16];
  std::vector<std::uint32_t> seen_more;
  std::size_t seen = 0;
  for (const gpu::Hit& h : list.hits) {
    const auto triangle = static_cast<std::uint32_t>(h.prim);
    if (triangle >= triangle_object.size())
      throw std::logic_error("SelectionCounts::add: triangle past the mesh");
    ++by_triangle[triangle];
    const std::uint32_t object = triangle_object[triangle];
    bool known = false;
    for (std::size_t i = 0; i < seen && !known; ++i)
      known = (i < 16 ? seen_small[i] : seen_more[i - 16]) == object;
    if (known) continue;
    if (seen < 16) {
      seen_small[seen] = object;
    } else {
      seen_more.push_back(object);
    }
    ++seen;
    ++by_object[object];
  }
}

Selection sorted_selection(double time, const SelectionCounts& counts,
                           std::span<const std::uint32_t> triangle_object) {
  Selection s;
  s.time = time;
  s.pixels = counts.pixels;
  s.background = counts.background;
  s.truncated = counts.truncated;
  std::map<std::uint32_t, std::uint64_t> by_object;
  for (const auto& [triangle, pixels] : counts.by_triangle) {
    if (triangle >= triangle_object.size())
      throw std::logic_error("sorted_selection: triangle past the mesh");
    const std::uint32_t object = triangle_object[triangle];
    s.triangles.push_back({triangle, object, pixels});
    if (!counts.lists) by_object[object] += pixels;
  }
  if (counts.lists) by_object.insert(counts.by_object.begin(), counts.by_object.end());
  for (const auto& [id, pixels] : by_object) s.objects.push_back({id, pixels});
  std::sort(s.objects.begin(), s.objects.end(), [](const auto& a, const auto& b) {
    return a.pixels != b.pixels ? a.pixels > b.pixels : a.id < b.id;
  });
  std::sort(s.triangles.begin(), s.triangles.end(), [](const auto& a, const auto& b) {
    return a.pixels != b.pixels ? a.pixels > b.pixels : a.triangle < b.triangle;
  });
  return s;
}

Selection execute(Caster& caster, const SelectArea& area, const SelectRequest& request,
                  std::span<const std::uint32_t> triangle_object,
                  const std::function<void()>& after_chunk, std::uint32_t chunk_pixels) {
  if (chunk_pixels == 0) throw std::logic_error("execute: no chunk size");
  const auto* polygon = std::get_if<SelectRequest::Polygon>(&request.region);
  const std::uint64_t width = area.view.size.x;
  // Select-through casts each pixel's list; a run then holds fewer pixels, so that its
  // hits stay within chunk_pixels.
  const HitsSpec spec = request.through ? HitsSpec::every(request.max_hits) : HitsSpec{};
  const Query query = spec.query();
  const std::uint64_t run_pixels = std::max<std::uint64_t>(1, chunk_pixels / query.slots);
  SelectionCounts counts;
  std::vector<gpu::Hit> hits;  // one run's: at most chunk_pixels (or one pixel's list)
  std::uint64_t cast_since_hook = 0;
  auto count = [&](std::size_t i) {
    if (request.through) {
      counts.add(
          ray_hits(spec, std::span<const gpu::Hit>(hits).subspan(i * query.slots, query.slots)),
          triangle_object);
    } else {
      counts.add(hits[i]);
    }
  };
  // A run: frame pixels first .. first + count - 1, of row y (a polygon's) or of whole rows
  // in a row (a rect as wide as the viewport, cast in one call).
  struct Run {
    std::uint64_t first = 0, count = 0;
    std::uint32_t y = 0;
  };
  Run run;
  auto cast = [&] {
    if (run.count == 0) return;
    if (cast_since_hook >= chunk_pixels && after_chunk) {
      after_chunk();
      cast_since_hook = 0;
    }
    hits.resize(run.count * query.slots);
    caster.query_frame(query, area.view, static_cast<std::uint32_t>(run.first), hits);
    if (polygon) {
      const PolygonRow row(*polygon, run.y + 0.5);
      const std::uint64_t x0 = run.first - run.y * width;
      for (std::size_t i = 0; i < run.count; ++i)
        if (row.inside(static_cast<double>(x0 + i) + 0.5)) count(i);
    } else {
      for (std::size_t i = 0; i < run.count; ++i) count(i);
    }
    cast_since_hook += run.count * query.slots;
    run.count = 0;
  };
  for (std::uint32_t y = area.lo.y; y <= area.hi.y; ++y) {
    const auto span = select_row_span(request, area, y);
    if (!span) continue;
    std::uint64_t first = y * width + span->first;
    std::uint64_t left = std::uint64_t{span->second} - span->first + 1;
    while (left > 0) {
      // A rect's rows join their run when they follow it in the frame; a polygon's rows
      // stay apart, each filtered by its own crossings.
      const bool joins = !polygon && run.count > 0 && run.first + run.count == first;
      if (!joins || run.count == run_pixels) {
        cast();
        run = {first, 0, y};
      }
      const std::uint64_t n = std::min<std::uint64_t>(left, run_pixels - run.count);
      run.count += n;
      first += n;
      left -= n;
    }
  }
  cast();
  Selection selection = sorted_selection(request.time, counts, triangle_object);
  selection.through = request.through;
  selection.max_hits = request.through ? request.max_hits : 0;
  return selection;
}

}  // namespace vkpick
