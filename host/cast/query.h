// What a cast answers per ray, for every backend (docs/conventions.md, "Queries"): the
// host's form of the engine's VkpQuery, free of the engine's header (the CPU reference and
// the fuzz targets build without it).
#ifndef VKPICK_HOST_CAST_QUERY_H
#define VKPICK_HOST_CAST_QUERY_H

#include <cstdint>

#include "shared/types.h"

namespace vkpick {

// What a cast answers per ray (docs/conventions.md, "Queries"; the engine's VkpQuery):
// the nearest hit, the first `slots` accepted hits in (t, prim) order (misses after the
// last), or whether any triangle is accepted (one hit: some accepted one, or a miss).
struct Query {
  uint32_t kind = gpu::QUERY_NEAREST;
  uint32_t slots = 1;
  static Query nearest() { return {}; }
  static Query hits(uint32_t k) { return {gpu::QUERY_HITS, k}; }
  static Query any() { return {gpu::QUERY_ANY, 1}; }
};

}  // namespace vkpick

#endif  // VKPICK_HOST_CAST_QUERY_H
