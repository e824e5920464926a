// The service protocol (docs/service.md): a request line or HTTP body parsed and checked
// into a typed request, error codes and their HTTP statuses, and the response objects.
//
// Both transports speak the same objects. Over stdio a request names its op:
//   {"id": 7, "op": "pick", "time": 0.5, "pixels": [[320, 240]]}
// over HTTP the route names it (POST /v1/pick) and "op" may be left out. Every response
// echoes the request's "id" (null when it had none); a failure is
//   {"id": 7, "error": {"code": "out_of_viewport", "message": "..."}}.
#ifndef VKPICK_SERVICE_PROTOCOL_H
#define VKPICK_SERVICE_PROTOCOL_H

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "service/limits.h"
#include "service/ops/ops.h"

namespace vkpick::service {

enum class ErrorCode {
  parse_error,      // not JSON (NaN and Infinity are not JSON either), or nested too deep
  unknown_op,       // "op" names no operation
  bad_request,      // wrong type, missing, unknown or repeated field, non-finite number, bad camera
  bad_path,         // a frame path that is absolute, has "..", or leaves --out-root
  out_of_viewport,  // a pixel, or a whole select region, outside the camera's viewport
  too_large,        // request bytes or rays per request past the limit
  unauthorized,     // missing or wrong bearer token
  forbidden,        // not allowed here (HTTP shutdown without a token, a foreign Host)
  not_found,        // HTTP: no such route
  method_not_allowed,    // HTTP: the route exists with another method
  exists,                // the frame file exists and "overwrite" was not set
  too_many_requests,     // the device queue is full
  overloaded,            // HTTP: too many connections at once
  timeout,               // not answered within the per-request time
  request_timeout,       // HTTP: the request itself did not arrive whole within the read deadline
  shutting_down,         // arrived after shutdown began
  device_lost,           // the Vulkan device was lost; the service cannot cast any more
  out_of_device_memory,  // the device ran out of memory for this request
  device_error,          // any other failure of the device or its driver
  io_error,              // writing a frame file failed
  bad_scene,             // a reload's mesh or camera could not be read (the old scene serves on)
  internal,              // a bug: please report it
};

inline constexpr std::size_t kErrorCodes = static_cast<std::size_t>(ErrorCode::internal) + 1;

const char* code_name(ErrorCode code);
int http_status(ErrorCode code);

// A request that fails with a code and a message for the client.
struct ServiceError : std::runtime_error {
  ServiceError(ErrorCode code, const std::string& message)
      : std::runtime_error(message), code(code) {}
  ErrorCode code;
};

std::optional<Op> op_from_name(std::string_view name);

struct Request {
  nlohmann::json id;  // null when the request had none
  Operation operation;
  Op op() const { return op_of(operation); }
};

// A request line or body: the request, or the error to answer with whatever id could be
// read.
struct Parsed {
  nlohmann::json id;
  std::optional<Request> request;
  std::optional<ServiceError> error;
};

// A stdio line: a JSON object with "op". Never throws.
Parsed parse_line(std::string_view line, const Limits& limits);

// An HTTP body for the route's op. An empty body is {}. "op", when given, must match the
// route. PUT /v1/camera also takes a bare camera file as its body. Never throws.
Parsed parse_body(Op op, std::string_view body, const Limits& limits);

nlohmann::json error_response(const nlohmann::json& id, ErrorCode code, const std::string& message);

// One response line without the newline. Invalid UTF-8 cannot reach here from parsed
// input, but messages quote input, so it is replaced rather than thrown on.
std::string dump(const nlohmann::json& response);

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_PROTOCOL_H
