// scripts/bench's check that contenders agree: a fast wrong answer is no result.
#ifndef VKPICK_BENCH_AGREEMENT_H
#define VKPICK_BENCH_AGREEMENT_H

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "shared/types.h"

namespace vkpick::bench {

// Hits of primary rays compared one by one. Same triangle and t within 1e-4 relative is
// `same`. A different triangle at the same t (1e-4 relative) is a `tie`: coincident
// triangles or a shared edge or vertex, where each tracer may pick either. A hit against
// a miss, or against a farther hit, is an `edge` when that (nearer) hit lies at its
// triangle's border (within 1e-4 in barycentrics, or within 1e-4 t in world units) or
// at the near/far clip (1e-4 relative): there the two intersection tests may round either
// way, and a test that is not watertight lets the ray slip through the crack between
// two triangles to a farther surface. Anything else is `bad`.
struct Agreement {
  uint64_t rays = 0, same = 0, ties = 0, edges = 0, bad = 0;
  std::vector<std::string> examples;  // the first few bad rays
  bool ok() const { return bad == 0; }
  nlohmann::json to_json() const;
};

enum class Verdict { same, tie, edge, bad };

// One ray's nearest hits (pixel `pixel` of the view), by the rules above.
Verdict compare_hit(const gpu::View& view, std::span<const gpu::Triangle> tris, uint32_t pixel,
                    const gpu::Hit& ours, const gpu::Hit& theirs);

// ours[pixel[i]] against theirs[i] (pixel empty: ours[i] against theirs[i]).
Agreement compare_hits(const gpu::View& view, std::span<const gpu::Triangle> tris,
                       std::span<const gpu::Hit> ours, std::span<const gpu::Hit> theirs,
                       std::span<const uint32_t> pixel = {});

// Hits of arbitrary rays (unit directions, tmin in origin.w, tmax in direction.w),
// ours[i] against theirs[i], by the same rules, with two differences: the clip is the
// ray's tmin/tmax (an infinite tmax none), and two t are also the same within 1e-6 of
// the origin's largest coordinate (about 8 float ulps of it), since a secondary ray's hit
// may lie far closer to its origin than 1e-4 of the origin's coordinates.
Verdict compare_ray_hit(const gpu::Ray& ray, std::span<const gpu::Triangle> tris,
                        const gpu::Hit& ours, const gpu::Hit& theirs);
Agreement compare_ray_hits(std::span<const gpu::Ray> rays, std::span<const gpu::Triangle> tris,
                           std::span<const gpu::Hit> ours, std::span<const gpu::Hit> theirs);

// Occlusion (any hit) flags of every pixel of the frame. Where they agree the pixel is
// `same`. Where they differ it is an `edge` only when a nearest hit of that pixel, ours
// or theirs, is borderline as above (the occlusion query runs the same triangle test as
// the nearest one, so only there may the two tracers round differently); else `bad`.
Agreement compare_occlusion(const gpu::View& view, std::span<const gpu::Triangle> tris,
                            std::span<const gpu::Hit> our_nearest,
                            std::span<const gpu::Hit> their_nearest, std::span<const uint8_t> ours,
                            std::span<const uint8_t> theirs);

// The first k hits of every pixel of the frame (k slots a pixel, accepted hits in (t,
// prim) order, then misses). Identical triangle lists with t within 1e-4 relative are
// `same`; the same hits in another order (triangles at the same t, which the two
// tracers' t, rounded differently, sort the other way round) are a `tie`. Otherwise the
// lists are compared below a cut, the smaller of the two lists' k-th t (a list with
// fewer than k hits is complete: no cut): every hit below the cut that is not
// borderline (and not at the cut within 1e-4 relative, where one list may keep a hit
// the other cut off) must be in the other list with the same triangle and t within 1e-4
// relative, and then the pixel is an `edge` (a borderline hit that one tracer reports
// and the other does not, which also shifts the hits after it); else `bad`.
Agreement compare_hit_lists(const gpu::View& view, std::span<const gpu::Triangle> tris, uint32_t k,
                            std::span<const gpu::Hit> ours, std::span<const gpu::Hit> theirs);

}  // namespace vkpick::bench

#endif  // VKPICK_BENCH_AGREEMENT_H
