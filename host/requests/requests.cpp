#include "requests/requests.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "base/json_text.h"
#include "base/parallel.h"

namespace vkpick {

namespace {

bool finite(glm::vec3 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool has_nan(glm::vec3 v) {
  return std::isnan(v.x) || std::isnan(v.y) || std::isnan(v.z);
}

// "<name> (x, y) is outside the WxH viewport".
std::string outside_text(const std::string& name, glm::uvec2 pixel, glm::uvec2 viewport) {
  return name + " (" + std::to_string(pixel.x) + ", " + std::to_string(pixel.y) +
         ") is outside the " + std::to_string(viewport.x) + "x" + std::to_string(viewport.y) +
         " viewport";
}

void check_ray(const gpu::Ray& ray, std::size_t index) {
  // The message is built only on failure: this runs once per ray of large NPY files.
  auto fail = [index](const std::string& why) {
    return InputError("ray " + std::to_string(index) + ": " + why);
  };
  auto check = [&](glm::vec3 v, const char* name) {
    if (has_nan(v)) throw fail(std::string(name) + " has a NaN");
    if (!finite(v)) throw fail(std::string(name) + " is not finite");
  };
  const glm::vec3 direction(ray.direction);
  const float tmin = ray.origin.w, tmax = ray.direction.w;
  check(glm::vec3(ray.origin), "origin");
  check(direction, "direction");
  if (direction == glm::vec3(0.0f)) throw fail("direction is zero");
  if (std::isnan(tmin)) throw fail("tmin is NaN");
  if (std::isnan(tmax)) throw fail("tmax is NaN");
  if (tmin > tmax) throw fail("tmin > tmax");
}

std::string viewport_text(const CameraSpec& camera) {
  return std::to_string(camera.width) + "x" + std::to_string(camera.height);
}

// Polygon coordinates are bounded far below where a crossing's arithmetic could overflow
// (to inf - inf, a NaN that lies on neither side of a pixel centre).
constexpr double kMaxPolygonCoordinate = 1e15;

SelectArea rect_area(const SelectRequest::Rect& r, const CameraSpec& camera) {
  const std::string text = "rect (" + std::to_string(r.x0) + ", " + std::to_string(r.y0) + ", " +
                           std::to_string(r.x1) + ", " + std::to_string(r.y1) + ")";
  if (r.x0 > r.x1)
    throw InputError(text + ": x0 " + std::to_string(r.x0) + " > x1 " + std::to_string(r.x1));
  if (r.y0 > r.y1)
    throw InputError(text + ": y0 " + std::to_string(r.y0) + " > y1 " + std::to_string(r.y1));
  const std::int64_t w = camera.width, h = camera.height;
  if (r.x1 < 0 || r.y1 < 0 || r.x0 >= w || r.y0 >= h)
    throw RegionOutsideViewport(text + " is outside the " + viewport_text(camera) + " viewport");
  SelectArea area{};
  area.lo = {static_cast<std::uint32_t>(std::max<std::int64_t>(r.x0, 0)),
             static_cast<std::uint32_t>(std::max<std::int64_t>(r.y0, 0))};
  area.hi = {static_cast<std::uint32_t>(std::min(r.x1, w - 1)),
             static_cast<std::uint32_t>(std::min(r.y1, h - 1))};
  return area;
}

SelectArea polygon_area(const SelectRequest::Polygon& polygon, const CameraSpec& camera) {
  if (polygon.size() < 3)
    throw InputError("polygon has " + std::to_string(polygon.size()) +
                     " vertices; at least 3 are needed");
  glm::dvec2 lo(kMaxPolygonCoordinate), hi(-kMaxPolygonCoordinate);
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const glm::dvec2 v = polygon[i];
    const std::string text = "polygon vertex " + std::to_string(i) + " (" + shortest_text(v.x) +
                             ", " + shortest_text(v.y) + ")";
    if (!std::isfinite(v.x) || !std::isfinite(v.y)) throw InputError(text + " is not finite");
    if (std::abs(v.x) > kMaxPolygonCoordinate || std::abs(v.y) > kMaxPolygonCoordinate)
      throw InputError(text + " is farther than 1e15 from the origin");
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  // Pixels whose centre (x + 0.5) can lie in [lo, hi], one more on each side: the exact
  // test decides, this only bounds the rows and columns it runs on.
  const double w = camera.width, h = camera.height;
  const double x0 = std::floor(lo.x - 0.5), x1 = std::ceil(hi.x - 0.5);
  const double y0 = std::floor(lo.y - 0.5), y1 = std::ceil(hi.y - 0.5);
  if (x1 < 0 || y1 < 0 || x0 >= w || y0 >= h)
    throw RegionOutsideViewport("polygon (x " + shortest_text(lo.x) + " .. " + shortest_text(hi.x) +
                                ", y " + shortest_text(lo.y) + " .. " + shortest_text(hi.y) +
                                ") is outside the " + viewport_text(camera) + " viewport");
  SelectArea area{};
  area.lo = {static_cast<std::uint32_t>(std::max(x0, 0.0)),
             static_cast<std::uint32_t>(std::max(y0, 0.0))};
  area.hi = {static_cast<std::uint32_t>(std::min(x1, w - 1)),
             static_cast<std::uint32_t>(std::min(y1, h - 1))};
  return area;
}

}  // namespace

PolygonRow::PolygonRow(std::span<const glm::dvec2> polygon, double py) {
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const glm::dvec2 a = polygon[i], b = polygon[j];
    // The documented test, term for term: a horizontal edge never crosses, and a vertex on
    // the line counts as lying on its y <= py side.
    if ((a.y > py) != (b.y > py))
      crossings_.push_back(a.x + (py - a.y) * (b.x - a.x) / (b.y - a.y));
  }
  std::sort(crossings_.begin(), crossings_.end());
}

bool PolygonRow::inside(double px) const {
  // px < x for an odd number of the crossings.
  const auto right = crossings_.end() - std::upper_bound(crossings_.begin(), crossings_.end(), px);
  return right % 2 == 1;
}

bool in_polygon(std::span<const glm::dvec2> polygon, double px, double py) {
  return PolygonRow(polygon, py).inside(px);
}

std::optional<std::pair<std::uint32_t, std::uint32_t>> select_row_span(const SelectRequest& request,
                                                                       const SelectArea& area,
                                                                       std::uint32_t y) {
  const auto* polygon = std::get_if<SelectRequest::Polygon>(&request.region);
  if (!polygon) return std::pair{area.lo.x, area.hi.x};
  const PolygonRow row(*polygon, y + 0.5);
  if (row.crossings().empty()) return std::nullopt;
  const double first = std::floor(row.crossings().front() - 0.5);
  const double last = std::ceil(row.crossings().back() - 0.5);
  if (last < area.lo.x || first > area.hi.x) return std::nullopt;
  std::int64_t xa = std::max<std::int64_t>(area.lo.x, static_cast<std::int64_t>(first));
  std::int64_t xb = std::min<std::int64_t>(area.hi.x, static_cast<std::int64_t>(last));
  while (xa <= xb && !row.inside(xa + 0.5)) ++xa;
  while (xb >= xa && !row.inside(xb + 0.5)) --xb;
  if (xa > xb) return std::nullopt;
  return std::pair{static_cast<std::uint32_t>(xa), static_cast<std::uint32_t>(xb)};
}

gpu::Ray make_ray(glm::vec3 origin, glm::vec3 direction, float tmin, float tmax) {
  gpu::Ray r{};
  r.origin = glm::vec4(origin, tmin);
  r.direction = glm::vec4(direction, tmax);
  return r;
}

PixelOutsideViewport::PixelOutsideViewport(std::size_t index, glm::uvec2 pixel, glm::uvec2 viewport)
    : InputError(outside_text("pixel", pixel, viewport)),
      index(index),
      pixel(pixel),
      viewport(viewport) {}

std::string PixelOutsideViewport::worded(const std::string& name) const {
  return outside_text(name, pixel, viewport);
}

namespace {

void check_hits(const HitsSpec& spec) {
  if (spec.mode == HitsSpec::Mode::first_k && (spec.k == 0 || spec.k > gpu::QUERY_MAX_SLOTS))
    throw InputError("hits " + std::to_string(spec.k) + " is not a count of 1 to " +
                     std::to_string(gpu::QUERY_MAX_SLOTS));
  if (spec.mode == HitsSpec::Mode::all &&
      (spec.max_hits == 0 || spec.max_hits >= gpu::QUERY_MAX_SLOTS))
    throw InputError("max hits " + std::to_string(spec.max_hits) + " is not a count of 1 to " +
                     std::to_string(gpu::QUERY_MAX_SLOTS - 1));
}

}  // namespace

Query HitsSpec::query() const {
  switch (mode) {
    case Mode::nearest: return Query::nearest();
    case Mode::first_k: return Query::hits(k);
    case Mode::all: return Query::hits(max_hits + 1);
    case Mode::any: return Query::any();
  }
  return Query::nearest();
}

HitsSpec parse_hits(const std::string& text, std::uint32_t max_hits, const std::string& name) {
  HitsSpec spec = text == "all" ? HitsSpec::every(max_hits) : HitsSpec{};
  if (text != "all") {
    std::uint64_t k = 0;
    const bool digits =
        !text.empty() && text.size() <= 9 &&
        std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (digits) k = std::stoull(text);
    if (!digits || k == 0 || k > gpu::QUERY_MAX_SLOTS)
      throw InputError(name + " is \"" + printable(text) + "\"; give all or a count of 1 to " +
                       std::to_string(gpu::QUERY_MAX_SLOTS));
    spec = HitsSpec::first(static_cast<std::uint32_t>(k));
  }
  check_hits(spec);
  return spec;
}

RayHits ray_hits(const HitsSpec& spec, std::span<const gpu::Hit> slots) {
  std::size_t n = 0;
  while (n < slots.size() && slots[n].prim >= 0) ++n;
  RayHits r;
  if (spec.mode == HitsSpec::Mode::all && n > spec.max_hits) {
    n = spec.max_hits;
    r.truncated = true;
  }
  r.hits = slots.first(n);
  return r;
}

gpu::View validate(const PickRequest& request, const CameraSpec& camera) {
  check_hits(request.hits);
  const gpu::View view = validate(FrameRequest{request.time}, camera);
  for (std::size_t i = 0; i < request.pixels.size(); ++i) {
    const glm::uvec2 p = request.pixels[i];
    if (p.x >= camera.width || p.y >= camera.height)
      throw PixelOutsideViewport(i, p, {camera.width, camera.height});
  }
  return view;
}

void validate(const CastRequest& request) {
  check_hits(request.hits);
  // On every core for large requests; the first bad ray is still the one named.
  parallel_for(
      request.rays.size(), 0, [&](std::size_t i) { check_ray(request.rays[i], i); }, kParallelRays);
}

void make_rays_validated(CastRequest& request, std::span<const float> rays6, float tmin,
                         float tmax) {
  check_hits(request.hits);
  request.rays.resize(rays6.size() / 6);
  parallel_for(
      request.rays.size(), 0,
      [&](std::size_t i) {
        const float* p = rays6.data() + 6 * i;
        request.rays[i] = make_ray({p[0], p[1], p[2]}, {p[3], p[4], p[5]}, tmin, tmax);
        check_ray(request.rays[i], i);
      },
      kParallelRays);
}

gpu::View validate(const FrameRequest& request, const CameraSpec& camera) {
  return make_gpu_view(view_frame_at(camera, request.time), camera);
}

SelectArea validate(const SelectRequest& request, const CameraSpec& camera) {
  if (request.through) check_hits(HitsSpec::every(request.max_hits));
  const gpu::View view = validate(FrameRequest{request.time}, camera);
  SelectArea area = std::visit(
      [&](const auto& region) {
        if constexpr (std::is_same_v<std::decay_t<decltype(region)>, SelectRequest::Rect>)
          return rect_area(region, camera);
        else
          return polygon_area(region, camera);
      },
      request.region);
  area.view = view;
  return area;
}

}  // namespace vkpick
