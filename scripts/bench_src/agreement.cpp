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
bool borderline(const gpu::View& view, std::span<const gpu::Triangle> tris, uint32_t pixel,
                const gpu::Hit& h) {
  const float c = 1.0f - h.a - h.b;
  if (std::min({h.a, h.b, c}) <= kRel) return true;
  // Distance to the border in world units: barycentric lambda_i times the triangle's
  // height over the edge opposite vertex i (2 area / |edge|).
  const gpu::Triangle& tri = tris[size_t(h.prim)];
  const glm::vec3 v0(tri.v0), v1(tri.v1), v2(tri.v2);
  const float area2 = glm::length(glm::cross(v1 - v0, v2 - v0));
  const float lambda[3] = {c, h.a, h.b};  // weights of v0, v1, v2
  const glm::vec3 opposite[3] = {v2 - v1, v2 - v0, v1 - v0};
  for (int i = 0; i < 3; ++i)
    if (lambda[i] * area2 / glm::length(opposite[i]) <= kRel * h.t) return true;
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

Agreement compare_hits(const gpu::View& view, std::span<const gpu::Triangle> tris,
                       std::span<const gpu::Hit> ours,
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
      if (close(a.t, b.t)) {
        if (a.prim == b.prim) ++g.same;
        else ++g.ties;
      } else if (borderline(view, tris, p, a.t < b.t ? a : b)) {
        ++g.edges;
      } else {
        bad = true;
      }
    } else if (borderline(view, tris, p, ha ? a : b)) {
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
