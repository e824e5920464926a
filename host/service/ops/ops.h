// The service's operations (docs/service.md): one type per op, holding what its request
// asked and, once submitted, what its answer needs.
//
// A stdio line or HTTP body is parsed (protocol.h) into one alternative of Operation and
// carried as it is: Service::submit visits it (each op's submit validates it against the
// scene and camera of the moment and answers at once, or makes the device job), Pending
// keeps it while the device works, and Service::finish visits it again (each device op's
// answer turns the device's result into the response). Each op's submit and answer are in
// ops/<op>.cpp; the bodies of the JSON ops are parsed in ops/parse.cpp, which the parser's
// fuzz target builds without the service (tests/fuzz). Image and reload are HTTP only
// (a PNG answer; a scene swap) and are entered through Service::image and
// Service::reload_request with their own types below, each parsed, submitted and answered
// in its file.
#ifndef VKPICK_SERVICE_OPS_OPS_H
#define VKPICK_SERVICE_OPS_OPS_H

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "scene/camera.h"
#include "requests/requests.h"
#include "frames/frame_images.h"
#include "service/limits.h"
#include "shared/types.h"

namespace vkpick::service {

struct Accepted;      // service.h: a request as the service took it
struct Response;      // service.h
struct DeviceJob;     // device_worker.h
struct DeviceResult;  // device_worker.h

// The JSON ops, in the order of Operation's alternatives (a counter each in info).
enum class Op { pick, cast, camera, frame, info, health, shutdown, select };
inline constexpr std::size_t kOps = 8;
// Each op's name in requests and in info's counters, in Op's order.
inline constexpr std::array<const char*, kOps> kOpNames = {"pick", "cast",   "camera",   "frame",
                                                           "info", "health", "shutdown", "select"};
inline const char* op_name(Op op) {
  return kOpNames[static_cast<std::size_t>(op)];
}

// What every JSON op type states: its Op, and whether it answers while the service shuts
// down (liveness and introspection answer then, and while the device hangs).
template <Op K, bool AnswersWhileShuttingDown = false>
struct OpKind {
  static constexpr Op kOp = K;
  static constexpr bool kAnswersWhileShuttingDown = AnswersWhileShuttingDown;
};

// Checks that the body of a request for `op` holds no fields but id and op (info, health
// and shutdown have none of their own). Throws ServiceError naming the unknown field.
void no_fields(const nlohmann::json& body, Op op);

// An op without fields of its own: parsing checks that the body has none.
template <class Self, Op K, bool AnswersWhileShuttingDown>
struct FieldlessOp : OpKind<K, AnswersWhileShuttingDown> {
  static Self parse(const nlohmann::json& body, const Limits&, bool) {
    no_fields(body, K);
    return {};
  }
};

// What a device op's submit gives: the answer at once (a refusal), or its device job.
using Submitted = std::variant<Response, DeviceJob>;

struct PickOp : OpKind<Op::pick> {
  PickRequest request;
  // Kept by submit for the answer: the view its pixels were cast in, the triangles at its
  // time.
  gpu::View view{};
  std::shared_ptr<const Mesh> mesh;

  static PickOp parse(const nlohmann::json& body, const Limits& limits, bool http);
  Submitted submit(Accepted& a);
  Response answer(const Accepted& a, DeviceResult r) const;
};

struct CastOp : OpKind<Op::cast> {
  CastRequest request;               // validated by parse: rays need no camera
  double time = 0;                   // when a moving scene is cast
  std::shared_ptr<const Mesh> mesh;  // kept by submit: the triangles at `time`

  static CastOp parse(const nlohmann::json& body, const Limits& limits, bool http);
  Submitted submit(Accepted& a);
  Response answer(const Accepted& a, DeviceResult r) const;
};

// Replaces the service's camera (a camera file's object; the whole body over HTTP).
struct CameraOp : OpKind<Op::camera> {
  CameraSpec camera;  // checked by parse_camera

  static CameraOp parse(const nlohmann::json& body, const Limits& limits, bool http);
  Response submit(Accepted& a);
};

// Casts every pixel and writes the frame's NPY file under --out-root.
struct FrameOp : OpKind<Op::frame> {
  FrameRequest frame;
  std::string path;  // relative to --out-root; checked by OutRoot
  bool overwrite = false;
  glm::uvec2 size{};  // kept by submit: the camera's viewport

  static FrameOp parse(const nlohmann::json& body, const Limits& limits, bool http);
  Submitted submit(Accepted& a);
  Response answer(const Accepted& a, DeviceResult r) const;
};

struct InfoOp : FieldlessOp<InfoOp, Op::info, true> {
  Response submit(Accepted& a);
};
struct HealthOp : FieldlessOp<HealthOp, Op::health, true> {
  Response submit(Accepted& a);
};
struct ShutdownOp : FieldlessOp<ShutdownOp, Op::shutdown, false> {
  Response submit(Accepted& a);
};

struct SelectOp : OpKind<Op::select> {
  SelectRequest request;
  std::shared_ptr<const Mesh> mesh;  // kept by submit: the triangles at its time

  static SelectOp parse(const nlohmann::json& body, const Limits& limits, bool http);
  Submitted submit(Accepted& a);
  Response answer(const Accepted& a, DeviceResult r) const;
};

using Operation =
    std::variant<PickOp, CastOp, CameraOp, FrameOp, InfoOp, HealthOp, ShutdownOp, SelectOp>;
static_assert(std::variant_size_v<Operation> == kOps, "Operation has an alternative an op");

namespace detail {
template <std::size_t... I>
constexpr bool ops_in_order(std::index_sequence<I...>) {
  return ((std::variant_alternative_t<I, Operation>::kOp == static_cast<Op>(I)) && ...);
}
}  // namespace detail
static_assert(detail::ops_in_order(std::make_index_sequence<kOps>()),
              "Operation's alternatives follow Op");

inline Op op_of(const Operation& operation) {
  return static_cast<Op>(operation.index());
}

// The body of a request for `op` (a stdio line's object, or an HTTP body: `http`), checked
// field by field. Throws ServiceError naming the bad field.
Operation parse_operation(Op op, const nlohmann::json& body, const Limits& limits, bool http);

// The largest width or height an image request may ask for.
inline constexpr std::uint32_t kMaxImageSide = 4096;

// GET /v1/image?time=T&kind=K[&width=W&height=H]: the picture of the frame at T of the
// current camera, at another viewport when given (ops/image.cpp).
struct ImageOp {
  double time = 0;
  ImageKind kind = ImageKind::shaded;
  std::optional<std::uint32_t> width, height;  // the camera's viewport when not given

  // The query string's parameters (each at most once). Throws ServiceError: bad_request
  // naming the parameter, too_large for a side past kMaxImageSide.
  static ImageOp parse(const std::multimap<std::string, std::string>& params);
};

// PUT /v1/scene: {"mesh": PATH, "camera": CAMERA or PATH} with paths under --scene-root
// (ops/reload.cpp).
struct ReloadOp {
  std::string mesh;
  nlohmann::json camera;  // a path, a camera object, or null: the current camera stays

  // The body's fields (mesh a string; no unknown field). Throws ServiceError.
  static ReloadOp parse(const nlohmann::json& body);
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_OPS_OPS_H
