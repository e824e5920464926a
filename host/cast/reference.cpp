#include "cast/reference.h"

#include <algorithm>
#include <cstddef>
#include <exception>
#include <limits>
#include <stdexcept>
#include <thread>
#include <vector>

#include "base/parallel.h"
#include "shared/raytrace.h"

namespace vkpick {
namespace {

void check_size(std::size_t rays, std::size_t out, const char* what) {
  if (rays != out)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(rays) + " rays but " +
                                std::to_string(out) + " output hits");
}

gpu::Hit pixel_hit(std::span<const gpu::Triangle> tris, const gpu::View& view, glm::uint x,
                   glm::uint y) {
  glm::vec3 o, d;
  float depth_scale;
  gpu::pixel_ray(view, x, y, o, d, depth_scale);
  return reference_nearest(tris, o, d, depth_scale, view.depth.x, view.depth.y);
}

}  // namespace

namespace {

// Whether triangle k is hit in range, into hit (the shader's accepted() in cast.glsl).
bool accepted(std::span<const gpu::Triangle> tris, std::size_t k, glm::vec3 o, glm::vec3 d,
              float depth_scale, float lo, float hi, gpu::Hit& hit) {
  const gpu::Triangle& tri = tris[k];
  if (tri.v0.w == 0.0f) return false;  // zero-area: never hit
  float t, a, b;
  if (!gpu::intersect_triangle(o, d, glm::vec3(tri.v0), glm::vec3(tri.v1), glm::vec3(tri.v2), t, a,
                               b) ||
      !gpu::in_range(t, depth_scale, lo, hi))
    return false;
  hit = {t, static_cast<int>(k), a, b};
  return true;
}

}  // namespace

gpu::Hit reference_nearest(std::span<const gpu::Triangle> tris, glm::vec3 o, glm::vec3 d,
                           float depth_scale, float lo, float hi) {
  gpu::Hit best{std::numeric_limits<float>::infinity(), -1, 0.0f, 0.0f};
  gpu::Hit h;
  for (std::size_t k = 0; k < tris.size(); ++k)
    if (accepted(tris, k, o, d, depth_scale, lo, hi, h) &&
        gpu::hit_closer(h.t, h.prim, best.t, best.prim))
      best = h;
  return best;
}

void reference_answer(std::span<const gpu::Triangle> tris, const Query& query, glm::vec3 o,
                      glm::vec3 d, float depth_scale, float lo, float hi, std::span<gpu::Hit> out) {
  const gpu::Hit miss{std::numeric_limits<float>::infinity(), -1, 0.0f, 0.0f};
  if (query.kind == gpu::QUERY_NEAREST) {
    out[0] = reference_nearest(tris, o, d, depth_scale, lo, hi);
    return;
  }
  // Every accepted hit, in index order; QUERY_ANY stops at the first.
  std::vector<gpu::Hit> list;
  gpu::Hit h;
  for (std::size_t k = 0; k < tris.size(); ++k) {
    if (!accepted(tris, k, o, d, depth_scale, lo, hi, h)) continue;
    list.push_back(h);
    if (query.kind == gpu::QUERY_ANY) break;
  }
  std::sort(list.begin(), list.end(), [](const gpu::Hit& x, const gpu::Hit& y) {
    return gpu::hit_closer(x.t, x.prim, y.t, y.prim);
  });
  for (std::size_t j = 0; j < out.size(); ++j) out[j] = j < list.size() ? list[j] : miss;
}

void reference_query_pixels(std::span<const gpu::Triangle> tris, const Query& query,
                            const gpu::View& view, std::span<const glm::uvec2> pixels,
                            std::span<gpu::Hit> out, unsigned threads) {
  const std::size_t slots = query.slots;
  check_size(pixels.size() * slots, out.size(), "reference_query_pixels");
  parallel_for(pixels.size(), threads, [&](std::size_t i) {
    glm::vec3 o, d;
    float depth_scale;
    gpu::pixel_ray(view, pixels[i].x, pixels[i].y, o, d, depth_scale);
    reference_answer(tris, query, o, d, depth_scale, view.depth.x, view.depth.y,
                     out.subspan(i * slots, slots));
  });
}

void reference_query_rays(std::span<const gpu::Triangle> tris, const Query& query,
                          std::span<const gpu::Ray> rays, std::span<gpu::Hit> out,
                          unsigned threads) {
  const std::size_t slots = query.slots;
  check_size(rays.size() * slots, out.size(), "reference_query_rays");
  parallel_for(rays.size(), threads, [&](std::size_t i) {
    const gpu::Ray& r = rays[i];
    reference_answer(tris, query, glm::vec3(r.origin), glm::vec3(r.direction), 1.0f, r.origin.w,
                     r.direction.w, out.subspan(i * slots, slots));
  });
}

void reference_cast_pixels(std::span<const gpu::Triangle> tris, const gpu::View& view,
                           std::span<const glm::uvec2> pixels, std::span<gpu::Hit> out,
                           unsigned threads) {
  check_size(pixels.size(), out.size(), "reference_cast_pixels");
  parallel_for(pixels.size(), threads,
               [&](std::size_t i) { out[i] = pixel_hit(tris, view, pixels[i].x, pixels[i].y); });
}

void reference_cast_frame(std::span<const gpu::Triangle> tris, const gpu::View& view,
                          std::span<gpu::Hit> out, unsigned threads) {
  const std::size_t w = view.size.x, h = view.size.y;
  check_size(w * h, out.size(), "reference_cast_frame");
  parallel_for(w * h, threads, [&](std::size_t k) {
    out[k] = pixel_hit(tris, view, static_cast<glm::uint>(k % w), static_cast<glm::uint>(k / w));
  });
}

void reference_cast_rays(std::span<const gpu::Triangle> tris, std::span<const gpu::Ray> rays,
                         std::span<gpu::Hit> out, unsigned threads) {
  check_size(rays.size(), out.size(), "reference_cast_rays");
  parallel_for(rays.size(), threads, [&](std::size_t i) {
    const gpu::Ray& r = rays[i];
    out[i] = reference_nearest(tris, glm::vec3(r.origin), glm::vec3(r.direction), 1.0f, r.origin.w,
                               r.direction.w);
  });
}

}  // namespace vkpick
