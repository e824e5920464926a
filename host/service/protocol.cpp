#include "service/protocol.h"

#include "base/errors.h"
#include "io/json_input.h"
#include "service/ops/fields.h"

namespace vkpick::service {

using nlohmann::json;
using namespace fields;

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

// Parses text into a JSON object, reading the id as early as it can.
json parse_object(std::string_view text, const Limits& limits, bool empty_is_object) {
  if (text.size() > limits.max_request_bytes)
    throw ServiceError(ErrorCode::too_large,
                       "request of " + std::to_string(text.size()) + " bytes; the limit is " +
                           std::to_string(limits.max_request_bytes) + " (--max-request-bytes)");
  if (empty_is_object && text.find_first_not_of(" \t\r\n") == std::string_view::npos)
    return json::object();
  json j;
  try {
    j = parse_json_input(text);
  } catch (const JsonInputError& e) {
    switch (e.kind) {
      case JsonInputError::Kind::too_deep: throw ServiceError(ErrorCode::parse_error, e.detail);
      case JsonInputError::Kind::not_json:
        throw ServiceError(ErrorCode::parse_error,
                           "not JSON (NaN and Infinity are not JSON either): " + e.detail);
      case JsonInputError::Kind::number_range: throw ServiceError(ErrorCode::bad_request, e.what());
      case JsonInputError::Kind::duplicate_key:
        throw ServiceError(ErrorCode::bad_request, e.what());
    }
    throw;
  }
  if (!j.is_object())
    throw ServiceError(ErrorCode::bad_request,
                       "a request must be a JSON object, not " + type_of(j));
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
    out.request = Request{out.id, body(j)};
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
      throw ServiceError(
          ErrorCode::unknown_op,
          "unknown op '" + name + "' (pick, cast, select, camera, frame, info, health, shutdown)");
    }
    return parse_operation(*parsed, j, limits, false);
  });
}

Parsed parse_body(Op op, std::string_view body, const Limits& limits) {
  return parse_with(body, limits, true, [&](const json& j) {
    if (const json* given = find(j, "op")) {
      if (!given->is_string() || given->get<std::string>() != op_name(op))
        bad(std::string("\"op\" in the body must be \"") + op_name(op) + "\" on this route");
    }
    return parse_operation(op, j, limits, true);
  });
}

}  // namespace vkpick::service
