// Embree 3 as a contender in scripts/bench: the mesh as one triangle geometry, and the
// same primary rays vkpick casts (origin, unit direction, near/far clip as tnear/tfar),
// or the same arbitrary rays, through rtcIntersect1 or coherent rtcIntersect8 packets of 4x2
// pixels, rtcOccluded1, or rtcIntersect1 with an intersection filter that collects the first K
// hits, on N threads.
#ifndef VKPICK_BENCH_EMBREE_CASTER_H
#define VKPICK_BENCH_EMBREE_CASTER_H

#include <embree3/rtcore.h>

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "scene/mesh.h"
#include "shared/types.h"

namespace vkpick::bench {

class EmbreeScene {
 public:
  // collect: the geometry gets the intersection filter that hits_frame needs (only such
  // a scene answers it; a separate scene, so that the nearest-hit casts of another one
  // never pay for a filter call per candidate hit).
  EmbreeScene(const Mesh& mesh, unsigned threads, bool collect = false);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  double build_ms() const { return build_ms_; }
  // Bytes Embree allocated for the scene (its memory monitor), after the build.
  int64_t bytes() const { return bytes_; }

  // Every pixel of the view, row-major, as gpu::Hit (t along the unit direction, prim,
  // barycentrics a = u, b = v). packet8: rtcIntersect8 with the coherent flag.
  void cast_frame(const gpu::View& view, bool packet8, std::vector<gpu::Hit>& hits) const;
  // Arbitrary rays (origin, direction, tmin in origin.w and tmax in direction.w as
  // tnear/tfar) through rtcIntersect1, in chunks of consecutive rays handed out to the
  // threads; hits[i] is ray i's, as cast_frame's.
  void cast_rays(std::span<const gpu::Ray> rays, std::vector<gpu::Hit>& hits) const;
  // Every pixel: 1 where rtcOccluded1 finds anything within tnear..tfar, else 0.
  void occluded_frame(const gpu::View& view, std::vector<uint8_t>& occluded) const;
  // Every pixel's first k hits, k slots a pixel (pixel i's at i * k) as vkpick's
  // QUERY_HITS lays them out: accepted hits sorted by (t, prim), then misses (t +inf,
  // prim -1). rtcIntersect1 with the filter keeping each ray's k nearest candidates in a
  // sorted list; it rejects a candidate while the list has room, so traversal goes on,
  // and once the list is full accepts it with tfar set to the list's k-th t, so
  // traversal skips what lies beyond. Needs a scene made with collect.
  void hits_frame(const gpu::View& view, uint32_t k, std::vector<gpu::Hit>& hits) const;

 private:
  void rows(const gpu::View& view, bool packet8, uint32_t y0, uint32_t y1,
            std::vector<gpu::Hit>& hits) const;
  // band(y0, y1) over bands of the frame's rows on threads_ threads.
  void bands(uint32_t height, const std::function<void(uint32_t, uint32_t)>& band) const;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  unsigned threads_;
  bool collect_;
  double build_ms_ = 0;
  int64_t bytes_ = 0;
};

}  // namespace vkpick::bench

#endif  // VKPICK_BENCH_EMBREE_CASTER_H
