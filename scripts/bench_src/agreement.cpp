#include "agreement.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "shared/raytrace.h"

namespace vkpick::bench {
namespace {

constexpr float kRel = 1e-4f;

bool close(float a, float b) {
  return std::abs(a - b) <= kRel * std::max(std::abs(a), std::abs(b));
}

// Whether a hit lies within 1e-4 of its triangle's border (barycentrics, or world units
// relative to t).
bool at_border(std::span<const gpu::Triangle> tris, const gpu::Hit& h) {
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
  return false;
}

// Whether a hit sits where another tracer may round it into a miss.
bool borderline(const gpu::View& view, std::span<const gpu::Triangle> tris, uint32_t pixel,
                const gpu::Hit& h) {
  if (at_border(tris, h)) return true;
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
  return {{"rays", rays}, {"same", same}, {"ties", ties},        {"edges", edges},
          {"bad", bad},   {"ok", ok()},   {"examples", examples}};
}

Verdict compare_hit(const gpu::View& view, std::span<const gpu::Triangle> tris, uint32_t p,
                    const gpu::Hit& a, const gpu::Hit& b) {
  const bool ha = a.prim >= 0, hb = b.prim >= 0;
  if (!ha && !hb) return Verdict::same;
  if (ha && hb) {
    if (close(a.t, b.t)) return a.prim == b.prim ? Verdict::same : Verdict::tie;
    return borderline(view, tris, p, a.t < b.t ? a : b) ? Verdict::edge : Verdict::bad;
  }
  return borderline(view, tris, p, ha ? a : b) ? Verdict::edge : Verdict::bad;
}

Agreement compare_hits(const gpu::View& view, std::span<const gpu::Triangle> tris,
                       std::span<const gpu::Hit> ours, std::span<const gpu::Hit> theirs,
                       std::span<const uint32_t> pixel) {
  Agreement g;
  for (size_t i = 0; i < theirs.size(); ++i) {
    const uint32_t p = pixel.empty() ? uint32_t(i) : pixel[i];
    const gpu::Hit& a = ours[p];
    const gpu::Hit& b = theirs[i];
    ++g.rays;
    switch (compare_hit(view, tris, p, a, b)) {
      case Verdict::same: ++g.same; break;
      case Verdict::tie: ++g.ties; break;
      case Verdict::edge: ++g.edges; break;
      case Verdict::bad:
        ++g.bad;
        if (g.examples.size() < 5) g.examples.push_back(describe(p, view, a, b));
        break;
    }
  }
  return g;
}

namespace {

// A ray's hit at its border or at the ray's tmin/tmax (an infinite tmax is no clip:
// close() would call every t close to it).
bool ray_borderline(const gpu::Ray& ray, std::span<const gpu::Triangle> tris, const gpu::Hit& h) {
  return at_border(tris, h) || close(h.t, ray.origin.w) ||
         (std::isfinite(ray.direction.w) && close(h.t, ray.direction.w));
}

// t of two hits of one ray within 1e-4 relative, or within 1e-6 times the origin's
// largest coordinate: a secondary ray's hit can lie much closer to its origin than the
// origin's coordinates are large (a bounce in a corner), and there the float rounding of
// vertex minus origin, about 1e-7 of those coordinates, is more than 1e-4 of t.
bool ray_close(const gpu::Ray& ray, float a, float b) {
  const float scale =
      std::max({std::abs(ray.origin.x), std::abs(ray.origin.y), std::abs(ray.origin.z)});
  return close(a, b) || std::abs(a - b) <= 1e-6f * scale;
}

}  // namespace

Verdict compare_ray_hit(const gpu::Ray& ray, std::span<const gpu::Triangle> tris, const gpu::Hit& a,
                        const gpu::Hit& b) {
  const bool ha = a.prim >= 0, hb = b.prim >= 0;
  if (!ha && !hb) return Verdict::same;
  if (ha && hb) {
    if (ray_close(ray, a.t, b.t)) return a.prim == b.prim ? Verdict::same : Verdict::tie;
    return ray_borderline(ray, tris, a.t < b.t ? a : b) ? Verdict::edge : Verdict::bad;
  }
  return ray_borderline(ray, tris, ha ? a : b) ? Verdict::edge : Verdict::bad;
}

Agreement compare_ray_hits(std::span<const gpu::Ray> rays, std::span<const gpu::Triangle> tris,
                           std::span<const gpu::Hit> ours, std::span<const gpu::Hit> theirs) {
  Agreement g;
  for (size_t i = 0; i < rays.size(); ++i) {
    const gpu::Hit& a = ours[i];
    const gpu::Hit& b = theirs[i];
    ++g.rays;
    switch (compare_ray_hit(rays[i], tris, a, b)) {
      case Verdict::same: ++g.same; break;
      case Verdict::tie: ++g.ties; break;
      case Verdict::edge: ++g.edges; break;
      case Verdict::bad: {
        ++g.bad;
        if (g.examples.size() < 5) {
          std::ostringstream s;
          const gpu::Ray& r = rays[i];
          s << "ray " << i << " (origin " << r.origin.x << " " << r.origin.y << " " << r.origin.z
            << ", direction " << r.direction.x << " " << r.direction.y << " " << r.direction.z
            << "): (t " << a.t << ", prim " << a.prim << ") vs (t " << b.t << ", prim " << b.prim
            << ")";
          g.examples.push_back(s.str());
        }
        break;
      }
    }
  }
  return g;
}

Agreement compare_occlusion(const gpu::View& view, std::span<const gpu::Triangle> tris,
                            std::span<const gpu::Hit> our_nearest,
                            std::span<const gpu::Hit> their_nearest, std::span<const uint8_t> ours,
                            std::span<const uint8_t> theirs) {
  Agreement g;
  for (size_t i = 0; i < theirs.size(); ++i) {
    const uint32_t p = uint32_t(i);
    ++g.rays;
    if (bool(ours[i]) == bool(theirs[i])) {
      ++g.same;
      continue;
    }
    const gpu::Hit& a = our_nearest[i];
    const gpu::Hit& b = their_nearest[i];
    if ((a.prim >= 0 && borderline(view, tris, p, a)) ||
        (b.prim >= 0 && borderline(view, tris, p, b))) {
      ++g.edges;
      continue;
    }
    ++g.bad;
    if (g.examples.size() < 5) {
      std::ostringstream s;
      s << "pixel (" << p % view.size.x << ", " << p / view.size.x << "): occluded " << int(ours[i])
        << " vs " << int(theirs[i]) << ", nearest (t " << a.t << ", prim " << a.prim << ") vs (t "
        << b.t << ", prim " << b.prim << ")";
      g.examples.push_back(s.str());
    }
  }
  return g;
}

namespace {

// Whether every hit of `from` below `cut` (that is not borderline, with skip_borderline)
// is in `in` (same triangle, t within kRel).
bool covered(const gpu::View& view, std::span<const gpu::Triangle> tris, uint32_t p,
             std::span<const gpu::Hit> from, std::span<const gpu::Hit> in, float cut,
             bool skip_borderline = true) {
  for (const gpu::Hit& h : from) {
    if (h.prim < 0) break;
    if (h.t >= cut || (std::isfinite(cut) && close(h.t, cut))) break;
    if (skip_borderline && borderline(view, tris, p, h)) continue;
    if (std::none_of(in.begin(), in.end(),
                     [&](const gpu::Hit& o) { return o.prim == h.prim && close(o.t, h.t); }))
      return false;
  }
  return true;
}

std::string describe_list(std::span<const gpu::Hit> l) {
  std::ostringstream s;
  s << "[";
  for (const gpu::Hit& h : l)
    if (h.prim >= 0)
      s << (&h == l.data() ? "" : ", ") << "(t " << h.t << ", prim " << h.prim << ")";
  s << "]";
  return s.str();
}

}  // namespace

Agreement compare_hit_lists(const gpu::View& view, std::span<const gpu::Triangle> tris, uint32_t k,
                            std::span<const gpu::Hit> ours, std::span<const gpu::Hit> theirs) {
  Agreement g;
  for (size_t i = 0; i * k < theirs.size(); ++i) {
    const uint32_t p = uint32_t(i);
    const auto a = ours.subspan(i * k, k), b = theirs.subspan(i * k, k);
    ++g.rays;
    bool identical = true;
    for (uint32_t j = 0; j < k && identical; ++j)
      identical = a[j].prim == b[j].prim && (a[j].prim < 0 || close(a[j].t, b[j].t));
    if (identical) {
      ++g.same;
      continue;
    }
    // The same hits in another order: triangles at the same t (1e-4 relative) that the
    // two tracers' t, rounded differently, sort the other way round.
    auto count = [](std::span<const gpu::Hit> l) {
      return std::count_if(l.begin(), l.end(), [](const gpu::Hit& h) { return h.prim >= 0; });
    };
    if (count(a) == count(b) && covered(view, tris, p, a, b, INFINITY, false) &&
        covered(view, tris, p, b, a, INFINITY, false)) {
      ++g.ties;
      continue;
    }
    // A full list says nothing beyond its k-th hit.
    float cut = INFINITY;
    if (a[k - 1].prim >= 0) cut = std::min(cut, a[k - 1].t);
    if (b[k - 1].prim >= 0) cut = std::min(cut, b[k - 1].t);
    if (covered(view, tris, p, a, b, cut) && covered(view, tris, p, b, a, cut)) {
      ++g.edges;
      continue;
    }
    ++g.bad;
    if (g.examples.size() < 5) {
      std::ostringstream s;
      s << "pixel (" << p % view.size.x << ", " << p / view.size.x << "): " << describe_list(a)
        << " vs " << describe_list(b);
      g.examples.push_back(s.str());
    }
  }
  return g;
}

}  // namespace vkpick::bench
