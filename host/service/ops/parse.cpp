// The bodies of the JSON ops (docs/service.md, "Requests and responses"), each checked
// field by field into its op's type; the envelope (size, JSON, "id", "op") is protocol.cpp's.
#include <cmath>
#include <cstdint>
#include <limits>

#include "base/errors.h"
#include "requests/requests.h"
#include "service/ops/fields.h"
#include "service/ops/ops.h"
#include "service/protocol.h"

namespace vkpick::service {

using nlohmann::json;
using namespace fields;

namespace {

void check_count(std::size_t n, const char* what, const Limits& limits) {
  if (n > limits.max_rays)
    throw ServiceError(ErrorCode::too_large, std::to_string(n) + " " + what +
                                                 " in one request; the limit is " +
                                                 std::to_string(limits.max_rays) + " (--max-rays)");
}

// A list's rays each take query().slots hits of the device's memory, so --max-rays bounds
// their hits, not only their rays: 64 rays with "hits": 1024 are 65536 hits.
void check_count(std::size_t n, const char* what, const HitsSpec& spec, const Limits& limits) {
  const std::size_t slots = spec.query().slots;
  if (slots == 1) return check_count(n, what, limits);
  if (n * slots > limits.max_rays)
    throw ServiceError(ErrorCode::too_large,
                       std::to_string(n) + " " + what + " of " + std::to_string(slots) +
                           " hit slots each (hits, or max_hits + 1 for \"all\") are " +
                           std::to_string(n * slots) + " hits in one request; the limit is " +
                           std::to_string(limits.max_rays) + " (--max-rays)");
}

// What a pick or a cast answers per ray (docs/service.md, "Requests and responses"): "hits": K |
// "all" with "max_hits" for "all", or "query": "nearest" | "any". Unset, the nearest hit.
HitsSpec hits_spec(const json& j) {
  const json* hits = find(j, "hits");
  const json* max_hits = find(j, "max_hits");
  const json* query = find(j, "query");
  bool any = false;
  if (query) {
    if (!query->is_string() ||
        (query->get<std::string>() != "nearest" && query->get<std::string>() != "any"))
      bad("query must be \"nearest\" or \"any\", not " + printable(query->dump().substr(0, 64)));
    any = query->get<std::string>() == "any";
  }
  if (any && hits)
    bad("\"hits\" and \"query\": \"any\" do not go together: an any-hit query answers whether a "
        "ray hits "
        "anything, not a list");
  const bool all = hits && hits->is_string() && hits->get<std::string>() == "all";
  if (max_hits && !all) bad("\"max_hits\" is the cap of \"hits\": \"all\" and goes only with it");
  if (any) return HitsSpec::any();
  if (!hits) return {};
  if (all) {
    const std::uint32_t cap = max_hits
                                  ? count_field(*max_hits, "max_hits", 1, gpu::QUERY_MAX_SLOTS - 1)
                                  : kDefaultMaxHits;
    return HitsSpec::every(cap);
  }
  if (hits->is_string())
    bad("hits must be a count or \"all\", not " + printable(hits->dump().substr(0, 64)));
  return HitsSpec::first(count_field(*hits, "hits", 1, gpu::QUERY_MAX_SLOTS));
}

glm::uvec2 pixel(const json& p, std::size_t i) {
  const std::string name = "pixels[" + std::to_string(i) + "]";
  if (!p.is_array() || p.size() != 2) bad(name + " must be [x, y]");
  std::int64_t xy[2];
  for (int k = 0; k < 2; ++k) {
    const json& c = p[static_cast<std::size_t>(k)];
    if (c.is_number_unsigned()) {
      const auto u = c.get<std::uint64_t>();
      xy[k] = u > UINT32_MAX ? std::int64_t{UINT32_MAX} + 1 : static_cast<std::int64_t>(u);
    } else if (c.is_number_integer()) {
      xy[k] = c.get<std::int64_t>();
    } else {
      bad(name + " must hold integers, not " + type_of(c));
    }
  }
  if (xy[0] < 0 || xy[1] < 0 || xy[0] > UINT32_MAX || xy[1] > UINT32_MAX)
    throw ServiceError(ErrorCode::out_of_viewport, name + " (" + p[0].dump() + ", " + p[1].dump() +
                                                       ") is outside the viewport");
  return {static_cast<std::uint32_t>(xy[0]), static_cast<std::uint32_t>(xy[1])};
}

// An integer of a rect, any int64 (the validator clips it to the viewport).
std::int64_t rect_coordinate(const json& c, std::size_t k) {
  const std::string name = "rect[" + std::to_string(k) + "]";
  if (c.is_number_unsigned() && c.get<std::uint64_t>() > std::uint64_t{INT64_MAX})
    bad(name + " is out of range");
  if (!c.is_number_integer()) bad(name + " must be an integer, not " + type_of(c));
  return c.get<std::int64_t>();
}

gpu::Ray ray(const json& r, std::size_t i) {
  const std::string name = "rays[" + std::to_string(i) + "]";
  glm::vec3 o, d;
  float tmin = kDefaultTmin, tmax = kDefaultTmax;
  if (r.is_array()) {
    // Open3D's layout: [ox, oy, oz, dx, dy, dz] or with tmin, tmax.
    if (r.size() != 6 && r.size() != 8) bad(name + " as an array must hold 6 or 8 numbers");
    for (int k = 0; k < 3; ++k) {
      o[k] = to_float(r[static_cast<std::size_t>(k)], name, false);
      d[k] = to_float(r[static_cast<std::size_t>(k + 3)], name, false);
    }
    if (r.size() == 8) {
      tmin = to_float(r[6], name + " tmin", true);
      tmax = to_float(r[7], name + " tmax", true);
    }
  } else if (r.is_object()) {
    only_keys(r, {"origin", "direction", "tmin", "tmax"}, name);
    o = vec3(require(r, "origin", name), name + ".origin");
    d = vec3(require(r, "direction", name), name + ".direction");
    // null stands for the default: JSON has no infinity.
    if (const json* v = find(r, "tmin"); v && !v->is_null())
      tmin = to_float(*v, name + ".tmin", true);
    if (const json* v = find(r, "tmax"); v && !v->is_null())
      tmax = to_float(*v, name + ".tmax", true);
  } else {
    bad(name + " must be an object {origin, direction, tmin, tmax} or an array of 6 or 8 numbers");
  }
  return make_ray(o, d, tmin, tmax);
}

}  // namespace

void no_fields(const json& j, Op op) {
  only_keys(j, {"id", "op"}, std::string("a ") + op_name(op) + " request");
}

PickOp PickOp::parse(const json& j, const Limits& limits, bool) {
  only_keys(j, {"id", "op", "time", "pixels", "hits", "max_hits", "query"}, "a pick request");
  PickOp op;
  PickRequest& r = op.request;
  if (const json* t = find(j, "time")) r.time = number(*t, "time");
  r.hits = hits_spec(j);
  const json& pixels = require(j, "pixels", "a pick request");
  if (!pixels.is_array()) bad("pixels must be an array of [x, y]");
  check_count(pixels.size(), "pixels", r.hits, limits);
  r.pixels.reserve(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) r.pixels.push_back(pixel(pixels[i], i));
  return op;
}

CastOp CastOp::parse(const json& j, const Limits& limits, bool) {
  only_keys(j, {"id", "op", "time", "rays", "hits", "max_hits", "query"}, "a cast request");
  CastOp r;
  if (const json* t = find(j, "time")) r.time = number(*t, "time");
  r.request.hits = hits_spec(j);
  const json& rays = require(j, "rays", "a cast request");
  if (!rays.is_array()) bad("rays must be an array");
  check_count(rays.size(), "rays", r.request.hits, limits);
  r.request.rays.reserve(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) r.request.rays.push_back(ray(rays[i], i));
  try {
    validate(r.request);
  } catch (const InputError& e) {
    bad(std::string("rays: ") + e.what());
  }
  return r;
}

CameraOp CameraOp::parse(const json& j, const Limits&, bool http) {
  const json* cam = find(j, "camera");
  if (!cam && http) {
    // PUT /v1/camera with the camera file itself as the body (a camera has no "camera" key).
    cam = &j;
  } else {
    only_keys(j, {"id", "op", "camera"}, "a camera request");
    if (!cam) bad("a camera request needs \"camera\" (the camera file's object)");
  }
  if (!cam->is_object()) bad("camera must be an object");
  try {
    CameraOp op;
    op.camera = parse_camera(*cam, "camera");
    return op;
  } catch (const InputError& e) {
    bad(e.what());
  }
}

FrameOp FrameOp::parse(const json& j, const Limits&, bool) {
  only_keys(j, {"id", "op", "time", "path", "overwrite"}, "a frame request");
  FrameOp r;
  if (const json* t = find(j, "time")) r.frame.time = number(*t, "time");
  const json& path = require(j, "path", "a frame request");
  if (!path.is_string()) bad("path must be a string");
  r.path = path.get<std::string>();
  if (const json* o = find(j, "overwrite")) {
    if (!o->is_boolean()) bad("overwrite must be true or false");
    r.overwrite = o->get<bool>();
  }
  return r;
}

SelectOp SelectOp::parse(const json& j, const Limits& limits, bool) {
  only_keys(j, {"id", "op", "time", "rect", "polygon", "through", "max_hits"}, "a select request");
  SelectOp r;
  if (const json* t = find(j, "time")) r.request.time = number(*t, "time");
  if (const json* through = find(j, "through")) {
    if (!through->is_boolean()) bad("through must be true or false");
    r.request.through = through->get<bool>();
  }
  if (const json* max_hits = find(j, "max_hits")) {
    if (!r.request.through)
      bad("\"max_hits\" is the cap of select-through's lists and goes only with \"through\": true");
    r.request.max_hits = count_field(*max_hits, "max_hits", 1, gpu::QUERY_MAX_SLOTS - 1);
  }
  const json* rect = find(j, "rect");
  const json* polygon = find(j, "polygon");
  if ((rect == nullptr) == (polygon == nullptr))
    bad("a select request needs exactly one of \"rect\" [x0, y0, x1, y1] and \"polygon\" [[x, y], "
        "...]");
  if (rect) {
    if (!rect->is_array() || rect->size() != 4) bad("rect must be [x0, y0, x1, y1] (integers)");
    r.request.region =
        SelectRequest::Rect{rect_coordinate((*rect)[0], 0), rect_coordinate((*rect)[1], 1),
                            rect_coordinate((*rect)[2], 2), rect_coordinate((*rect)[3], 3)};
    return r;
  }
  if (!polygon->is_array()) bad("polygon must be an array of [x, y]");
  check_count(polygon->size(), "polygon vertices", limits);
  SelectRequest::Polygon vertices;
  vertices.reserve(polygon->size());
  for (std::size_t i = 0; i < polygon->size(); ++i) {
    const std::string name = "polygon[" + std::to_string(i) + "]";
    const json& v = (*polygon)[i];
    if (!v.is_array() || v.size() != 2) bad(name + " must be [x, y]");
    vertices.push_back({number(v[0], name + "[0]"), number(v[1], name + "[1]")});
  }
  r.request.region = std::move(vertices);
  return r;
}

namespace {

template <std::size_t... I>
Operation parse_as(Op op, const json& j, const Limits& limits, bool http,
                   std::index_sequence<I...>) {
  using Parser = Operation (*)(const json&, const Limits&, bool);
  static constexpr Parser kParsers[] = {[](const json& b, const Limits& l, bool h) -> Operation {
    return std::variant_alternative_t<I, Operation>::parse(b, l, h);
  }...};
  return kParsers[static_cast<std::size_t>(op)](j, limits, http);
}

}  // namespace

Operation parse_operation(Op op, const json& j, const Limits& limits, bool http) {
  return parse_as(op, j, limits, http, std::make_index_sequence<kOps>());
}

}  // namespace vkpick::service
