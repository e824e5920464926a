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

// ours[pixel[i]] against theirs[i] (pixel empty: ours[i] against theirs[i]).
Agreement compare_hits(const gpu::View& view, std::span<const gpu::Triangle> tris,
                       std::span<const gpu::Hit> ours,
                       std::span<const gpu::Hit> theirs, std::span<const uint32_t> pixel = {});

}  // namespace vkpick::bench

#endif  // VKPICK_BENCH_AGREEMENT_H
