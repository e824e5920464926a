// Embree 3 as a contender in scripts/bench: the mesh as one triangle geometry, and the
// same primary rays vkpick casts (origin, unit direction, near/far clip as tnear/tfar),
// through rtcIntersect1 or coherent rtcIntersect8 packets of 4x2 pixels, on N threads.
#ifndef VKPICK_BENCH_EMBREE_CASTER_H
#define VKPICK_BENCH_EMBREE_CASTER_H

#include <embree3/rtcore.h>

#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "shared/types.h"

namespace vkpick::bench {

class EmbreeScene {
 public:
  EmbreeScene(const Mesh& mesh, unsigned threads);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  double build_ms() const { return build_ms_; }
  // Bytes Embree allocated for the scene (its memory monitor), after the build.
  int64_t bytes() const { return bytes_; }

  // Every pixel of the view, row-major, as gpu::Hit (t along the unit direction, prim,
  // barycentrics a = u, b = v). packet8: rtcIntersect8 with the coherent flag.
  void cast_frame(const gpu::View& view, bool packet8, std::vector<gpu::Hit>& hits) const;

 private:
  void rows(const gpu::View& view, bool packet8, uint32_t y0, uint32_t y1,
            std::vector<gpu::Hit>& hits) const;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  unsigned threads_;
  double build_ms_ = 0;
  int64_t bytes_ = 0;
};

}  // namespace vkpick::bench

#endif  // VKPICK_BENCH_EMBREE_CASTER_H
