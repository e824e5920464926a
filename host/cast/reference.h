// The CPU reference caster: the oracle the GPU results are checked against. It runs the
// shader's arithmetic (shaders/shared/raytrace.h, compiled with -ffp-contract=off) in the
// shader's order: every triangle in ascending index, zero-area ones (v0.w == 0) skipped,
// the nearest accepted hit kept with hit_closer. Each ray is independent, so results do not
// depend on the thread count.
#ifndef VKPICK_HOST_CAST_REFERENCE_H
#define VKPICK_HOST_CAST_REFERENCE_H

#include <span>

#include <glm/glm.hpp>

#include "cast/query.h"
#include "shared/types.h"

namespace vkpick {

// The nearest hit of the ray o + t d among tris whose t * depth_scale lies in [lo, hi];
// a miss is t = +inf, prim = -1, a = b = 0.
gpu::Hit reference_nearest(std::span<const gpu::Triangle> tris, glm::vec3 o, glm::vec3 d,
                           float depth_scale, float lo, float hi);

// query's answer for one ray into out (query.slots hits): the first slots accepted hits in
// (t, prim) order then misses (QUERY_HITS), the nearest (QUERY_NEAREST), or the first
// accepted triangle in index order (QUERY_ANY).
void reference_answer(std::span<const gpu::Triangle> tris, const Query& query, glm::vec3 o,
                      glm::vec3 d, float depth_scale, float lo, float hi, std::span<gpu::Hit> out);

// threads: worker threads to use, 0 for std::thread::hardware_concurrency(). The output
// span must have one element per ray (std::invalid_argument otherwise).

// Rays through the centres of the given pixels (MODE_PIXELS), visible in eye depth
// [view.depth.x, view.depth.y]. Pixels are not range-checked, as in the shader.
void reference_cast_pixels(std::span<const gpu::Triangle> tris, const gpu::View& view,
                           std::span<const glm::uvec2> pixels, std::span<gpu::Hit> out,
                           unsigned threads = 0);

// Every pixel of the viewport, row-major: out[y * w + x] (MODE_FRAME).
void reference_cast_frame(std::span<const gpu::Triangle> tris, const gpu::View& view,
                          std::span<gpu::Hit> out, unsigned threads = 0);

// Arbitrary rays, each accepted in [origin.w, direction.w] (MODE_RAYS).
void reference_cast_rays(std::span<const gpu::Triangle> tris, std::span<const gpu::Ray> rays,
                         std::span<gpu::Hit> out, unsigned threads = 0);

// query's answers (query.slots hits each, ray or pixel i's at i * slots; out must hold
// exactly that many) for pixels and for arbitrary rays.
void reference_query_pixels(std::span<const gpu::Triangle> tris, const Query& query,
                            const gpu::View& view, std::span<const glm::uvec2> pixels,
                            std::span<gpu::Hit> out, unsigned threads = 0);
void reference_query_rays(std::span<const gpu::Triangle> tris, const Query& query,
                          std::span<const gpu::Ray> rays, std::span<gpu::Hit> out,
                          unsigned threads = 0);

}  // namespace vkpick

#endif  // VKPICK_HOST_CAST_REFERENCE_H
