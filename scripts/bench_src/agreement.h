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
// a miss is an `edge` when the hit lies within 1e-4 (barycentric) of its triangle's
// border or (relative) of the near/far clip: there the two intersection tests may round
// either way. Anything else is `bad`.
struct Agreement {
  uint64_t rays = 0, same = 0, ties = 0, edges = 0, bad = 0;
  std::vector<std::string> examples;  // the first few bad rays
  bool ok() const { return bad == 0; }
  nlohmann::json to_json() const;
};

// ours[pixel[i]] against theirs[i] (pixel empty: ours[i] against theirs[i]).
Agreement compare_hits(const gpu::View& view, std::span<const gpu::Hit> ours,
                       std::span<const gpu::Hit> theirs, std::span<const uint32_t> pixel = {});

}  // namespace vkpick::bench

#endif  // VKPICK_BENCH_AGREEMENT_H
