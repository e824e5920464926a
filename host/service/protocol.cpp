#include "service/protocol.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>

#include "base/errors.h"
#include "io/json_input.h"
#include "requests/requests.h"

namespace vkpick::service {

using nlohmann::json;

const char* code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::parse_error: return "parse_error";
    case ErrorCode::unknown_op: return "unknown_op";
    case ErrorCode::bad_request: return "bad_request";
    case ErrorCode::bad_path: return "bad_path";
    case ErrorCode::out_of_viewport: return "out_of_viewport";
    case ErrorCode::too_large: return "too_large";
    case ErrorCode::unauthorized: return "unauthorized";
    case ErrorCode::forbidden: return "forbidden";
    case ErrorCode::not_found: return "not_found";
    case ErrorCode::method_not_allowed: return "method_not_allowed";
    case ErrorCode::exists: return "exists";
    case ErrorCode::too_many_requests: return "too_many_requests";
    case ErrorCode::overloaded: return "overloaded";
    case ErrorCode::timeout: return "timeout";
    case ErrorCode::request_timeout: return "request_timeout";
    case ErrorCode::shutting_down: return "shutting_down";
    case ErrorCode::device_lost: return "device_lost";
    case ErrorCode::out_of_device_memory: return "out_of_device_memory";
    case ErrorCode::device_error: return "device_error";
    case ErrorCode::io_error: return "io_error";
    case ErrorCode::bad_scene: return "bad_scene";
    case ErrorCode::internal: return "internal";
  }
  return "internal";
}

int http_status(ErrorCode code) {
  switch (code) {
    case ErrorCode::parse_error:
    case ErrorCode::unknown_op:
    case ErrorCode::bad_request:
    case ErrorCode::bad_path:
    case ErrorCode::out_of_viewport: return 400;
    case ErrorCode::unauthorized: return 401;
    case ErrorCode::forbidden: return 403;
    case ErrorCode::not_found: return 404;
    case ErrorCode::method_not_allowed: return 405;
    case ErrorCode::request_timeout: return 408;
    case ErrorCode::exists: return 409;
    case ErrorCode::bad_scene: return 422;
    case ErrorCode::too_large: return 413;
    case ErrorCode::too_many_requests: return 429;
    case ErrorCode::overloaded:
    case ErrorCode::timeout:
    case ErrorCode::shutting_down:
    case ErrorCode::device_lost:
    case ErrorCode::out_of_device_memory: return 503;
    case ErrorCode::device_error:
    case ErrorCode::io_error:
    case ErrorCode::internal: return 500;
  }
  return 500;
}

const char* op_name(Op op) {
  switch (op) {
    case Op::pick: return "pick";
    case Op::cast: return "cast";
    case Op::camera: return "camera";
    case Op::frame: return "frame";
    case Op::info: return "info";
    case Op::health: return "health";
    case Op::shutdown: return "shutdown";
    case Op::select: return "select";
  }
  return "?";
}

std::optional<Op> op_from_name(std::string_view name) {
  for (std::size_t i = 0; i < kOps; ++i)
    if (name == op_name(static_cast<Op>(i))) return static_cast<Op>(i);
  return std::nullopt;
}

json error_response(const json& id, ErrorCode code, const std::string& message) {
  return {{"id", id}, {"error", {{"code", code_name(code)}, {"message", message}}}};
}

std::string dump(const json& response) {
  return response.dump(-1, ' ', false, json::error_handler_t::replace);
}

namespace {

// Field readers. Each throws ServiceError(bad_request) naming the field.
[[noreturn]] void bad(const std::string& what) { throw ServiceError(ErrorCode::bad_request, what); }

std::string type_of(const json& j) { return j.type_name(); }

double number(const json& j, const std::string& name) {
  if (!j.is_number()) bad(name + " must be a number, not " + type_of(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) bad(name + " must be finite");
  return v;
}

// A float32 value; `allow_infinite` for tmin/tmax, where +-inf is meaningful.
float to_float(const json& j, const std::string& name, bool allow_infinite) {
  if (!j.is_number()) bad(name + " must be a number, not " + type_of(j));
  const double v = j.get<double>();
  const float f = static_cast<float>(v);
  if (!allow_infinite && !std::isfinite(f))
    bad(name + " must be finite (and within float32 range)");
  return f;
}

glm::vec3 vec3(const json& j, const std::string& name) {
  if (!j.is_array() || j.size() != 3) bad(name + " must be an array of 3 numbers");
  return {to_float(j[0], name + "[0]", false), to_float(j[1], name + "[1]", false),
          to_float(j[2], name + "[2]", false)};
}

// The object's keys must all be known: a typo must not pass silently.
void only_keys(const json& j, std::initializer_list<const char*> keys, const std::string& what) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const char* k : keys) known = known || it.key() == k;
    if (!known) bad("unknown key '" + printable(it.key()) + "' in " + what);
  }
}

const json* find(const json& j, const char* key) {
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

const json& require(const json& j, const char* key, const std::string& what) {
  const json* v = find(j, key);
  if (!v) bad(what + " needs \"" + key + "\"");
  return *v;
}

void check_count(std::size_t n, const char* what, const Limits& limits) {
  if (n > limits.max_rays)
    throw ServiceError(ErrorCode::too_large, std::to_string(n) + " " + what + " in one request; the limit is " +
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
                           " hit slots each (hits, or max_hits + 1 for \"all\") are " + std::to_string(n * slots) +
                           " hits in one request; the limit is " + std::to_string(limits.max_rays) +
                           " (--max-rays)");
}

// A count field that must be an integer lo..hi.
std::uint32_t count_field(const json& j, const std::string& name, std::uint32_t lo, std::uint32_t hi) {
  if (!j.is_number_integer()) bad(name + " must be an integer, not " + type_of(j));
  const bool in_range = j.is_number_unsigned() ? j.get<std::uint64_t>() >= lo && j.get<std::uint64_t>() <= hi
                                               : j.get<std::int64_t>() >= std::int64_t{lo} &&
                                                     j.get<std::int64_t>() <= std::int64_t{hi};
  if (!in_range) bad(name + " is " + j.dump() + "; give a count of " + std::to_string(lo) + " to " + std::to_string(hi));
  return static_cast<std::uint32_t>(j.get<std::uint64_t>());
}

// What a pick or a cast answers per ray (docs/service.md, "Requests and responses"): "hits": K | "all"
// with "max_hits" for "all", or "query": "nearest" | "any". Unset, the nearest hit.
HitsSpec hits_spec(const json& j) {
  const json* hits = find(j, "hits");
  const json* max_hits = find(j, "max_hits");
  const json* query = find(j, "query");
  bool any = false;
  if (query) {
    if (!query->is_string() || (query->get<std::string>() != "nearest" && query->get<std::string>() != "any"))
      bad("query must be \"nearest\" or \"any\", not " + printable(query->dump().substr(0, 64)));
    any = query->get<std::string>() == "any";
  }
  if (any && hits)
    bad("\"hits\" and \"query\": \"any\" do not go together: an any-hit query answers whether a ray hits "
        "anything, not a list");
  const bool all = hits && hits->is_string() && hits->get<std::string>() == "all";
  if (max_hits && !all) bad("\"max_hits\" is the cap of \"hits\": \"all\" and goes only with it");
  if (any) return HitsSpec::any();
  if (!hits) return {};
  if (all) {
    const std::uint32_t cap = max_hits ? count_field(*max_hits, "max_hits", 1, gpu::QUERY_MAX_SLOTS - 1)
                                       : kDefaultMaxHits;
    return HitsSpec::every(cap);
  }
  if (hits->is_string()) bad("hits must be a count or \"all\", not " + printable(hits->dump().substr(0, 64)));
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
    throw ServiceError(ErrorCode::out_of_viewport,
                       name + " (" + p[0].dump() + ", " + p[1].dump() + ") is outside the viewport");
  return {static_cast<std::uint32_t>(xy[0]), static_cast<std::uint32_t>(xy[1])};
}

PickRequest pick_body(const json& j, const Limits& limits) {
  only_keys(j, {"id", "op", "time", "pixels", "hits", "max_hits", "query"}, "a pick request");
  PickRequest r;
  if (const json* t = find(j, "time")) r.time = number(*t, "time");
  r.hits = hits_spec(j);
  const json& pixels = require(j, "pixels", "a pick request");
  if (!pixels.is_array()) bad("pixels must be an array of [x, y]");
  check_count(pixels.size(), "pixels", r.hits, limits);
  r.pixels.reserve(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) r.pixels.push_back(pixel(pixels[i], i));
  return r;
}

// An integer of a rect, any int64 (the validator clips it to the viewport).
std::int64_t rect_coordinate(const json& c, std::size_t k) {
  const std::string name = "rect[" + std::to_string(k) + "]";
  if (c.is_number_unsigned() && c.get<std::uint64_t>() > std::uint64_t{INT64_MAX})
    bad(name + " is out of range");
  if (!c.is_number_integer()) bad(name + " must be an integer, not " + type_of(c));
  return c.get<std::int64_t>();
}

SelectRequest select_body(const json& j, const Limits& limits) {
  only_keys(j, {"id", "op", "time", "rect", "polygon", "through", "max_hits"}, "a select request");
  SelectRequest r;
  if (const json* t = find(j, "time")) r.time = number(*t, "time");
  if (const json* through = find(j, "through")) {
    if (!through->is_boolean()) bad("through must be true or false");
    r.through = through->get<bool>();
  }
  if (const json* max_hits = find(j, "max_hits")) {
    if (!r.through) bad("\"max_hits\" is the cap of select-through's lists and goes only with \"through\": true");
    r.max_hits = count_field(*max_hits, "max_hits", 1, gpu::QUERY_MAX_SLOTS - 1);
  }
  const json* rect = find(j, "rect");
  const json* polygon = find(j, "polygon");
  if ((rect == nullptr) == (polygon == nullptr))
    bad("a select request needs exactly one of \"rect\" [x0, y0, x1, y1] and \"polygon\" [[x, y], ...]");
  if (rect) {
    if (!rect->is_array() || rect->size() != 4) bad("rect must be [x0, y0, x1, y1] (integers)");
    r.region = SelectRequest::Rect{rect_coordinate((*rect)[0], 0), rect_coordinate((*rect)[1], 1),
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
  r.region = std::move(vertices);
  return r;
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
    if (const json* v = find(r, "tmin"); v && !v->is_null()) tmin = to_float(*v, name + ".tmin", true);
    if (const json* v = find(r, "tmax"); v && !v->is_null()) tmax = to_float(*v, name + ".tmax", true);
  } else {
    bad(name + " must be an object {origin, direction, tmin, tmax} or an array of 6 or 8 numbers");
  }
  return make_ray(o, d, tmin, tmax);
}

CastRequest cast_body(const json& j, const Limits& limits, double& time) {
  only_keys(j, {"id", "op", "time", "rays", "hits", "max_hits", "query"}, "a cast request");
  if (const json* t = find(j, "time")) time = number(*t, "time");
  CastRequest r;
  r.hits = hits_spec(j);
  const json& rays = require(j, "rays", "a cast request");
  if (!rays.is_array()) bad("rays must be an array");
  check_count(rays.size(), "rays", r.hits, limits);
  r.rays.reserve(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) r.rays.push_back(ray(rays[i], i));
  try {
    validate(r);
  } catch (const InputError& e) {
    bad(std::string("rays: ") + e.what());
  }
  return r;
}

CameraRequest camera_body(const json& j, bool bare_allowed) {
  const json* cam = find(j, "camera");
  if (!cam && bare_allowed) {
    // PUT /v1/camera with the camera file itself as the body (a camera has no "camera" key).
    cam = &j;
  } else {
    only_keys(j, {"id", "op", "camera"}, "a camera request");
    if (!cam) bad("a camera request needs \"camera\" (the camera file's object)");
  }
  if (!cam->is_object()) bad("camera must be an object");
  try {
    return {parse_camera(*cam, "camera")};
  } catch (const InputError& e) {
    bad(e.what());
  }
}

FrameFileRequest frame_body(const json& j) {
  only_keys(j, {"id", "op", "time", "path", "overwrite"}, "a frame request");
  FrameFileRequest r;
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

Request body_for(Op op, const json& j, const Limits& limits, bool http) {
  Request r;
  r.op = op;
  switch (op) {
    case Op::pick: r.body = pick_body(j, limits); break;
    case Op::cast: r.body = cast_body(j, limits, r.cast_time); break;
    case Op::camera: r.body = camera_body(j, http); break;
    case Op::frame: r.body = frame_body(j); break;
    case Op::select: r.body = select_body(j, limits); break;
    case Op::info:
    case Op::health:
    case Op::shutdown: only_keys(j, {"id", "op"}, std::string("a ") + op_name(op) + " request"); break;
  }
  return r;
}

// Parses text into a JSON object, reading the id as early as it can.
json parse_object(std::string_view text, const Limits& limits, bool empty_is_object) {
  if (text.size() > limits.max_request_bytes)
    throw ServiceError(ErrorCode::too_large, "request of " + std::to_string(text.size()) +
                                                 " bytes; the limit is " +
                                                 std::to_string(limits.max_request_bytes) +
                                                 " (--max-request-bytes)");
  if (empty_is_object && text.find_first_not_of(" \t\r\n") == std::string_view::npos) return json::object();
  json j;
  try {
    j = parse_json_input(text);
  } catch (const JsonInputError& e) {
    switch (e.kind) {
      case JsonInputError::Kind::too_deep: throw ServiceError(ErrorCode::parse_error, e.detail);
      case JsonInputError::Kind::not_json:
        throw ServiceError(ErrorCode::parse_error, "not JSON (NaN and Infinity are not JSON either): " + e.detail);
      case JsonInputError::Kind::number_range: throw ServiceError(ErrorCode::bad_request, e.what());
      case JsonInputError::Kind::duplicate_key: throw ServiceError(ErrorCode::bad_request, e.what());
    }
    throw;
  }
  if (!j.is_object()) throw ServiceError(ErrorCode::bad_request, "a request must be a JSON object, not " + type_of(j));
  return j;
}

// The id may be a string, a number or null; anything else is refused (and not echoed).
json read_id(const json& j) {
  const json* id = find(j, "id");
  if (!id) return nullptr;
  if (id->is_string() || id->is_number() || id->is_null()) return *id;
  bad("id must be a string, a number or null");
}

template <class Body>
Parsed parse_with(std::string_view text, const Limits& limits, bool empty_is_object, Body&& body) {
  Parsed out;
  json j;
  try {
    j = parse_object(text, limits, empty_is_object);
    out.id = read_id(j);
    out.request = body(j);
    out.request->id = out.id;
  } catch (const ServiceError& e) {
    out.request.reset();
    out.error = e;
  } catch (const std::exception& e) {
    // nlohmann type errors and the like: a bug of ours, but still the client's answer.
    out.request.reset();
    out.error = ServiceError(ErrorCode::bad_request, e.what());
  }
  return out;
}

}  // namespace

Parsed parse_line(std::string_view line, const Limits& limits) {
  return parse_with(line, limits, false, [&](const json& j) {
    const json& op = require(j, "op", "a request");
    if (!op.is_string()) bad("op must be a string");
    const auto parsed = op_from_name(op.get<std::string>());
    if (!parsed) {
      std::string name = op.get<std::string>();
      if (name.size() > 64) name = name.substr(0, 64) + "...";
      throw ServiceError(ErrorCode::unknown_op,
                         "unknown op '" + name + "' (pick, cast, select, camera, frame, info, health, shutdown)");
    }
    return body_for(*parsed, j, limits, false);
  });
}

Parsed parse_body(Op op, std::string_view body, const Limits& limits) {
  return parse_with(body, limits, true, [&](const json& j) {
    if (const json* given = find(j, "op")) {
      if (!given->is_string() || given->get<std::string>() != op_name(op))
        bad(std::string("\"op\" in the body must be \"") + op_name(op) + "\" on this route");
    }
    return body_for(op, j, limits, true);
  });
}

}  // namespace vkpick::service
