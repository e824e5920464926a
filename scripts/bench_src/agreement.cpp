#include "agreement.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "shared/raytrace.h"

namespace vkpick::bench {
namespace {

constexpr float kRel = 1e-4f;

bool close(float a, float b) { return std::abs(a - b) <= kRel * std::max(std::abs(a), std::abs(b)); }

// Whether a hit sits where another tracer may round it into a miss.
bool borderline(const gpu::View& view, uint32_t pixel, const gpu::Hit& h) {
  const float c = 1.0f - h.a - h.b;
  if (std::min({h.a, h.b, c}) <= kRel) return true;
  glm::vec3 o, d;
  float depth_scale;
  gpu::pixel_ray(view, pixel % view.size.x, pixel / view.size.x, o, d, depth_scale);
  const float depth = h.t * depth_scale;
  return close(depth, view.depth.x) || close(depth, view.depth.y);
}

std::string describe(uint32_t pixel, const gpu::View& view, const gpu::Hit& a, const gpu::Hit& b) {
  std::ostringstream s;
  s << "pixel (" << pixel % view.size.x << ", " << pixel / view.size.x << "): (t " << a.t
    << ", prim " << a.prim << ") vs (t " << b.t << ", prim " << b.prim << ")";
  return s.str();
}

}  // namespace

nlohmann::json Agreement::to_json() const {
  return {{"rays", rays}, {"same", same}, {"ties", ties}, {"edges", edges},
          {"bad", bad},   {"ok", ok()},   {"examples", examples}};
}

Agreement compare_hits(const gpu::View& view, std::span<const gpu::Hit> ours,
                       std::span<const gpu::Hit> theirs, std::span<const uint32_t> pixel) {
  Agreement g;
  for (size_t i = 0; i < theirs.size(); ++i) {
    const uint32_t p = pixel.empty() ? uint32_t(i) : pixel[i];
    const gpu::Hit& a = ours[p];
    const gpu::Hit& b = theirs[i];
    ++g.rays;
    const bool ha = a.prim >= 0, hb = b.prim >= 0;
    bool bad = false;
    if (!ha && !hb) {
      ++g.same;
    } else if (ha && hb) {
      if (!close(a.t, b.t)) bad = true;
      else if (a.prim == b.prim) ++g.same;
      else ++g.ties;
    } else if (borderline(view, p, ha ? a : b)) {
      ++g.edges;
    } else {
      bad = true;
    }
    if (bad) {
      ++g.bad;
      if (g.examples.size() < 5) g.examples.push_back(describe(p, view, a, b));
    }
  }
  return g;
}

}  // namespace vkpick::bench
