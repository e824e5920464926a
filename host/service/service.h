// The service core behind both transports: the mesh, the current camera, the device
// worker, counters and uptime. A transport turns bytes into a Parsed request, submits it
// and writes the Response it waits for; what each op does is its type's (ops/ops.h).
//
// Ordering: a request takes its camera when it is submitted, so over stdio a pick after a
// camera line sees the new camera even though the pick is batched with others later.
#ifndef VKPICK_SERVICE_SERVICE_H
#define VKPICK_SERVICE_SERVICE_H

#include <array>
#include <atomic>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "cast/caster.h"
#include "requests/requests.h"
#include "scene/camera.h"
#include "scene/mesh.h"
#include "scene/scene_setup.h"
#include "service/device_worker.h"
#include "service/images.h"
#include "service/limits.h"
#include "service/ops/ops.h"
#include "service/out_root.h"
#include "service/protocol.h"

namespace vkpick::service {

struct ServiceOptions {
  Limits limits;
  std::string out_root;               // empty: the frame op is refused
  Backend backend = Backend::vulkan;  // for info
  Accel accel = Accel::bvh;           // for info
  std::function<void()> on_shutdown;  // called when a shutdown request is answered
  // Called (on the device thread) when the device was lost and could not be made again:
  // the service should exit so that its supervisor starts it anew.
  std::function<void()> on_device_gone;
  // PUT /v1/scene reads meshes and camera files only under this folder; empty: refused.
  std::string scene_root;
  // --animation of `vkpick serve`, also for reloaded scenes. A scene that moves is cast at
  // each request's time (pick, select, frame and image at theirs, cast at its "time").
  std::string animation;
};

// Makes the caster factory of a scene: the device worker of a scene calls it once, and
// again whenever the device is lost (a moving scene's caster at time 0).
using SceneFactory = std::function<CasterFactory(std::shared_ptr<const SceneSetup>)>;

// One scene as it serves: the mesh (a moving scene's at time 0), its hash, its pictures'
// data and the device worker that holds it on the device. A reload makes a new one beside
// the old; requests hold the scene they were accepted on until they are answered, so the
// old one lives (and its worker answers its queue) until its last request is done.
struct LiveScene {
  LiveScene(std::shared_ptr<const SceneSetup> setup, const SceneFactory& factory,
            const Limits& limits, std::function<void()> on_device_gone);
  ~LiveScene();  // stops the worker, adding its validation messages to `retired`
  // The triangles at time tau (for points, normals and pictures): `mesh` for a static
  // scene; a moving scene's flattened at tau, the latest few times kept (up to 8, fewer
  // for a large scene).
  std::shared_ptr<const Mesh> mesh_at(double tau) const;
  bool moves() const { return setup->moves(); }

  std::shared_ptr<std::atomic<std::uint32_t>> retired;
  const std::shared_ptr<const SceneSetup> setup;
  const Mesh& mesh;
  const std::string hash;
  const Bounds bounds = mesh_bounds(mesh);  // info's, for the viewer's orbit centre
  const ImageScene image_scene;
  ImageCache image_cache;

 private:
  mutable std::mutex moved_mu_;
  mutable std::vector<std::pair<double, std::shared_ptr<const Mesh>>> moved_;  // newest last

 public:
  DeviceWorker worker;  // last: its thread may call mesh_at
};

struct Response {
  nlohmann::json body;
  int http_status = 200;
};

class Service;

// A request as the service accepted it: what its op's submit and answer see.
struct Accepted {
  Service* service = nullptr;
  nlohmann::json id;
  std::shared_ptr<LiveScene> scene;  // the scene it is answered from
  Clock::time_point deadline{};
  // The error response with the request's id (counted in info).
  Response error(ErrorCode code, const std::string& message) const;
};

// GET /v1/image's answer: the PNG, or the error response.
struct ImageAnswer {
  std::shared_ptr<const FramePictures> pictures;  // null on error
  std::optional<Response> error;
  bool cached = false;
};

// A submitted request: answered at once, or waiting for the device.
class Pending {
 public:
  // The response; waits at most until the request's deadline, then answers timeout.
  Response wait();

 private:
  friend class Service;
  Accepted accepted_;
  std::optional<Response> ready_;
  // Waiting for the device: the op (with what its answer needs) and the job's result.
  Operation operation_;
  std::future<DeviceResult> future_;
};

class Service {
 public:
  // make_scene makes each scene's caster factory, which makes the device's caster from the
  // host's copy of the scene: once at the start, and again whenever the device is lost
  // (docs/service.md, "Recovery").
  Service(SceneSetup scene, CameraSpec camera, SceneFactory make_scene, ServiceOptions options);
  ~Service();

  Pending submit(Parsed parsed);
  Response handle(Parsed parsed) { return submit(std::move(parsed)).wait(); }

  // The pictures of the frame at q.time of the current camera (q.width x q.height when
  // given), from the cache or cast on the device and waited for (at most the per-request
  // time). ops/image.cpp.
  ImageAnswer image(const ImageOp& q);

  // From now on requests are answered shutting_down; work already queued is finished.
  void begin_shutdown();
  bool shutting_down() const { return shutting_down_; }
  // The device was lost and recovery gave up.
  std::string device_name() const { return scene()->worker.device_name(); }
  bool device_gone() const { return scene()->worker.status().state == DeviceState::failed; }
  // Finishes the device's queue and stops its thread (after begin_shutdown).
  void drain();

  std::uint32_t validation_messages() const;

  // Loads `scene` beside the scene serving now (a new device worker from the factory) and
  // swaps it in, with `camera` when given (else the current camera stays). Requests
  // accepted before the swap are answered from the old scene. Throws (the old scene then
  // keeps serving) when the new one cannot be put on the device. Returns the new hash.
  std::string reload(SceneSetup scene, std::optional<CameraSpec> camera);
  // PUT /v1/scene: {"mesh": PATH, "camera": CAMERA or PATH} with paths under
  // --scene-root (docs/service.md, "Reload"). ops/reload.cpp.
  Response reload_request(std::string_view body);
  std::string mesh_hash() const { return scene()->hash; }

  nlohmann::json health_json() const;  // ops/health.cpp
  nlohmann::json info_json() const;    // ops/info.cpp
  const Limits& limits() const { return options_.limits; }
  const std::string& scene_root() const { return options_.scene_root; }
  const ServiceOptions& options() const { return options_; }

  // Errors a transport answers by itself (HTTP: unknown route, bad token, too many
  // connections), so info counts them too.
  void count_error(ErrorCode code);
  // The error response, counted.
  Response error(const nlohmann::json& id, ErrorCode code, const std::string& message);

  // What the ops ask of the service (ops/).
  // The scene and the camera of one moment (a reload swaps both together).
  struct Moment {
    std::shared_ptr<LiveScene> scene;
    std::shared_ptr<const CameraSpec> camera;
  };
  Moment moment() const;
  void set_camera(std::shared_ptr<const CameraSpec> camera);
  const OutRoot* out_root() const { return out_root_.get(); }  // null without --out-root

 private:
  friend class Pending;
  Response finish(Pending& p);
  std::shared_ptr<const CameraSpec> camera() const;
  std::shared_ptr<LiveScene> scene() const;

  SceneFactory make_scene_;
  std::atomic<std::uint64_t> images_{0}, image_cache_hits_{0};
  ServiceOptions options_;
  std::unique_ptr<OutRoot> out_root_;
  const Clock::time_point started_;

  // The scene and the camera, swapped together under camera_mu_ by a reload.
  mutable std::mutex camera_mu_;
  std::shared_ptr<LiveScene> scene_;
  std::shared_ptr<const CameraSpec> camera_;
  std::mutex reload_mu_;  // one reload at a time
  std::atomic<std::uint64_t> reloads_{0}, failed_reloads_{0};
  // Validation messages of the device workers of scenes already replaced.
  std::shared_ptr<std::atomic<std::uint32_t>> retired_validation_ =
      std::make_shared<std::atomic<std::uint32_t>>(0);

  std::atomic<bool> shutting_down_{false};
  std::array<std::atomic<std::uint64_t>, kOps> by_op_{};
  std::array<std::atomic<std::uint64_t>, kErrorCodes> by_error_{};
  std::atomic<std::uint64_t> requests_{0}, responses_{0};
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_SERVICE_H
