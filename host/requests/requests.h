// The request layer: what every front end (the `vkpick` commands, the service, the Python
// package) asks of a Caster, defined once. A front end maps its input (options, JSON, NPY
// files) onto a request, checks it with the request's one validator (here) and runs it
// with the request's one executor (requests/executors.h); it only words the errors and
// formats the answers. Nothing here knows CLI11, JSON, HTTP or the engine. The scene the
// requests run on is opened by load/open_scene.h (the mesh, and the camera when none is
// given).
//
// A ray is o + t d with t in units of |d| (d need not be unit, as in Open3D and Embree);
// a hit counts for tmin <= t <= tmax and t > 0. tmin defaults to 0 and tmax to +inf.
//
// A frame request's executor is tiled and streams to sinks: frames/frame_executor.h.
#ifndef VKPICK_HOST_REQUESTS_REQUESTS_H
#define VKPICK_HOST_REQUESTS_REQUESTS_H

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <glm/glm.hpp>

#include "base/errors.h"
#include "cast/query.h"
#include "scene/camera.h"
#include "scene/mesh.h"
#include "shared/types.h"

namespace vkpick {

inline constexpr float kDefaultTmin = 0.0f;
inline constexpr float kDefaultTmax = std::numeric_limits<float>::infinity();

// What a pick or a cast answers per ray (docs/conventions.md, "Queries"): the nearest hit
// (the default), the first K accepted hits, every accepted hit up to max_hits, or whether
// any triangle is accepted.
inline constexpr std::uint32_t kDefaultMaxHits = 64;
struct HitsSpec {
  enum class Mode { nearest, first_k, all, any };
  Mode mode = Mode::nearest;
  std::uint32_t k = 1;                       // first_k: K
  std::uint32_t max_hits = kDefaultMaxHits;  // all: the cap
  // first_k or all: the answer is a list of hits per ray.
  bool lists() const { return mode == Mode::first_k || mode == Mode::all; }
  // The backends' query: all keeps one hit more than it reports, to know whether the cap
  // cut the list.
  Query query() const;
  static HitsSpec first(std::uint32_t k) { return {Mode::first_k, k, kDefaultMaxHits}; }
  static HitsSpec every(std::uint32_t max_hits = kDefaultMaxHits) {
    return {Mode::all, 1, max_hits};
  }
  static HitsSpec any() { return {Mode::any, 1, kDefaultMaxHits}; }
};

// "all" or a count 1..QUERY_MAX_SLOTS, as --hits and the service's "hits" give it, with
// max_hits the cap of "all" (1..QUERY_MAX_SLOTS - 1). Throws InputError naming the value
// as `name` (e.g. "--hits").
HitsSpec parse_hits(const std::string& text, std::uint32_t max_hits, const std::string& name);

// One ray's list (HitsSpec::lists()), from its query().slots hits: the accepted hits in
// (t, prim) order, at most K or max_hits, and whether more than max_hits were accepted.
// A hit is `shared` with the one before it when their t are equal (a ray through an edge
// or a vertex reports every triangle there; a user counting surfaces drops these).
struct RayHits {
  std::span<const gpu::Hit> hits;
  bool truncated = false;
  bool shared(std::size_t j) const { return j > 0 && hits[j].t == hits[j - 1].t; }
};
RayHits ray_hits(const HitsSpec& spec, std::span<const gpu::Hit> slots);

// The nearest hit (or another HitsSpec's answer) under pixels of the camera's viewport at
// time `time`.
struct PickRequest {
  double time = 0.0;               // tau in [0, duration] (any finite time for a static camera)
  std::vector<glm::uvec2> pixels;  // (0, 0) is the top-left
  HitsSpec hits;
};

// The nearest hit (or another HitsSpec's answer) of arbitrary rays.
struct CastRequest {
  std::vector<gpu::Ray> rays;  // as made by make_ray
  HitsSpec hits;
};

// The nearest hit under every pixel of the camera's viewport at time `time`.
struct FrameRequest {
  double time = 0.0;
};

// A selection's rectangle of pixels. (Outside SelectRequest: a nested struct's default
// member initializers are not usable until the enclosing struct is complete, so a variant
// of it there would not be default-constructible.)
struct SelectRect {
  std::int64_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // inclusive pixel bounds; may leave the viewport
};

// The objects and triangles seen (the nearest hit) in a region of the camera's viewport at
// time `time`: a rectangle of pixels or a polygon (docs/conventions.md, "Selection").
// Select-through (`through`) counts instead every triangle and object a selected pixel's
// ray hits at any depth (HitsSpec::every(max_hits)), each once per pixel.
struct SelectRequest {
  using Rect = SelectRect;
  using Polygon =
      std::vector<glm::dvec2>;  // vertices in pixel coordinates, (0, 0) the top-left corner
  double time = 0.0;
  std::variant<Rect, Polygon> region;
  bool through = false;
  std::uint32_t max_hits = kDefaultMaxHits;  // through: the cap of each pixel's list
};

// What a selection's executor needs: the view and the region's pixel box clipped to the
// viewport (inclusive; a polygon's box holds every pixel whose centre may be inside).
struct SelectArea {
  gpu::View view;
  glm::uvec2 lo, hi;
};

// A ray as users give it, packed as the backends take it (tmin in origin.w, tmax in
// direction.w). Unchecked: validate() checks a cast's rays.
gpu::Ray make_ray(glm::vec3 origin, glm::vec3 direction, float tmin = kDefaultTmin,
                  float tmax = kDefaultTmax);

// The failure of a pick's pixel check, kept structured so each front end words it its
// own way; what() is the command line's wording, "pixel (x, y) is outside the WxH viewport".
struct PixelOutsideViewport : InputError {
  PixelOutsideViewport(std::size_t index, glm::uvec2 pixel, glm::uvec2 viewport);
  // "<name> (x, y) is outside the WxH viewport".
  std::string worded(const std::string& name) const;
  std::size_t index;  // into PickRequest::pixels
  glm::uvec2 pixel, viewport;
};

// The failure of a selection whose region lies wholly outside the viewport; a front end may
// answer it as it answers a pixel outside the viewport.
struct RegionOutsideViewport : InputError {
  using InputError::InputError;
};

// A polygon's crossings with the line y = py, sorted: the edges' crossing test of
// in_polygon for one pixel row at once, so a row costs one pass over the edges.
class PolygonRow {
 public:
  PolygonRow(std::span<const glm::dvec2> polygon, double py);
  // An odd number of crossings x with px < x.
  bool inside(double px) const;
  const std::vector<double>& crossings() const { return crossings_; }

 private:
  std::vector<double> crossings_;
};

// Whether the pixel centre (px, py) is inside the polygon by the even-odd rule, with the
// crossing test of docs/conventions.md ("Selection"), in double: a centre exactly on a left
// edge is inside, on a right edge outside.
bool in_polygon(std::span<const glm::dvec2> polygon, double px, double py);

// The pixels of row y (inside the area's box) that a selection casts: [first, last] of the
// row's selected pixels, or nothing when the row has none. Every pixel of a rect's span is
// selected; a polygon's span is cast and then filtered by in_polygon.
std::optional<std::pair<std::uint32_t, std::uint32_t>> select_row_span(const SelectRequest& request,
                                                                       const SelectArea& area,
                                                                       std::uint32_t y);

// The validators. Each throws InputError naming the problem, or returns what the executor
// needs.
//   pick:  the time and the camera at that time (view_frame_at: time outside the animation,
//          eye on the look-at point, up along the view), then every pixel inside the
//          viewport (PixelOutsideViewport for the first that is not). Returns the view.
//   cast:  every ray's origin and direction finite, the direction non-zero, tmin and tmax
//          not NaN and tmin <= tmax; the message names the first bad ray ("ray I: ...").
//   frame: the time and the camera at that time, as for a pick. Returns the view.
//   select: the time and the camera at that time, as for a pick; a rect with x0 <= x1 and
//          y0 <= y1, a polygon of at least 3 finite vertices; the region clipped to the
//          viewport, RegionOutsideViewport when nothing of it is left; through: max_hits as
//          for hits. Returns the view and the clipped box.
//   hits (of a pick or a cast): K in 1..QUERY_MAX_SLOTS, max_hits in 1..QUERY_MAX_SLOTS - 1.
gpu::View validate(const PickRequest& request, const CameraSpec& camera);
void validate(const CastRequest& request);
// A cast request from N rays of 6 floats (origin xyz, direction xyz) and one interval, made
// and validated in one pass over them (the same checks and errors as validate): fills
// `request.rays` (`request.hits` as given).
void make_rays_validated(CastRequest& request, std::span<const float> rays6, float tmin,
                         float tmax);
gpu::View validate(const FrameRequest& request, const CameraSpec& camera);
SelectArea validate(const SelectRequest& request, const CameraSpec& camera);

}  // namespace vkpick

#endif  // VKPICK_HOST_REQUESTS_REQUESTS_H
