#include "service/service.h"

#include <algorithm>
#include <iostream>
#include <type_traits>

#include "base/errors.h"
#include "cast/scene_caster.h"

namespace vkpick::service {

using nlohmann::json;

namespace {

// The times of a moving scene whose triangles LiveScene::mesh_at keeps: up to 8, as many
// as fit in 8M triangles, and at least 2 (the time being cast and the next).
std::size_t moved_meshes_kept(const Mesh& mesh) {
  const std::size_t fit = (std::size_t{8} << 20) / std::max<std::size_t>(mesh.triangles.size(), 1);
  return std::clamp<std::size_t>(fit, 2, 8);
}

}  // namespace

LiveScene::LiveScene(std::shared_ptr<const SceneSetup> s, const SceneFactory& factory,
                     const Limits& limits, std::function<void()> on_device_gone)
    : setup(std::move(s)),
      mesh(setup->mesh),
      hash(mesh_hash(mesh)),
      image_scene(mesh, kImageKinds),
      worker(factory(setup), limits, std::move(on_device_gone),
             setup->moves() ? SceneMover([this](Caster& caster, double tau) {
               move_scene_to(caster, *setup, tau, *mesh_at(tau));
             })
                            : SceneMover()) {}

std::shared_ptr<const Mesh> LiveScene::mesh_at(double tau) const {
  if (!setup->moves()) return std::shared_ptr<const Mesh>(setup, &setup->mesh);
  {
    std::lock_guard lk(moved_mu_);
    for (const auto& [t, m] : moved_)
      if (t == tau) return m;
  }
  auto m = std::make_shared<const Mesh>(setup->mesh_at(tau));
  std::lock_guard lk(moved_mu_);
  if (moved_.size() >= moved_meshes_kept(setup->mesh)) moved_.erase(moved_.begin());
  moved_.emplace_back(tau, m);
  return m;
}

LiveScene::~LiveScene() {
  worker.stop();
  if (retired) *retired += worker.status().validation_messages;
}

Service::Service(SceneSetup scene, CameraSpec camera, SceneFactory make_scene,
                 ServiceOptions options)
    : make_scene_(std::move(make_scene)),
      options_(std::move(options)),
      out_root_(options_.out_root.empty() ? nullptr : std::make_unique<OutRoot>(options_.out_root)),
      started_(Clock::now()),
      scene_(std::make_shared<LiveScene>(std::make_shared<const SceneSetup>(std::move(scene)),
                                         make_scene_, options_.limits, options_.on_device_gone)),
      camera_(std::make_shared<const CameraSpec>(std::move(camera))) {
  scene_->retired = retired_validation_;
}

Service::~Service() {
  begin_shutdown();
  drain();
}

void Service::begin_shutdown() {
  shutting_down_ = true;
}

void Service::drain() {
  scene()->worker.stop();
}

std::uint32_t Service::validation_messages() const {
  return *retired_validation_ + scene()->worker.status().validation_messages;
}

std::shared_ptr<const CameraSpec> Service::camera() const {
  std::lock_guard lk(camera_mu_);
  return camera_;
}

std::shared_ptr<LiveScene> Service::scene() const {
  std::lock_guard lk(camera_mu_);
  return scene_;
}

Service::Moment Service::moment() const {
  std::lock_guard lk(camera_mu_);
  return {scene_, camera_};
}

void Service::set_camera(std::shared_ptr<const CameraSpec> camera) {
  std::lock_guard lk(camera_mu_);
  camera_ = std::move(camera);
}

std::string Service::reload(SceneSetup scene, std::optional<CameraSpec> camera) {
  std::lock_guard serial(reload_mu_);
  if (shutting_down_) throw ServiceError(ErrorCode::shutting_down, "the service is shutting down");
  std::shared_ptr<const CameraSpec> cam;
  if (camera) {
    cam = std::make_shared<const CameraSpec>(std::move(*camera));
    if (cam->is_static) view_frame_at(*cam, 0.0);  // throws InputError for a degenerate camera
  }
  // Made and uploaded while the old scene serves; only the swap below is under the lock.
  auto next = std::make_shared<LiveScene>(std::make_shared<const SceneSetup>(std::move(scene)),
                                          make_scene_, options_.limits, options_.on_device_gone);
  next->retired = retired_validation_;
  std::shared_ptr<LiveScene> old;
  {
    std::lock_guard lk(camera_mu_);
    old = std::move(scene_);
    scene_ = next;
    if (cam) camera_ = cam;
  }
  ++reloads_;
  std::cerr << "vkpick serve: scene reloaded: " << next->mesh.source << " ("
            << next->mesh.triangles.size() << " triangles, hash " << next->hash << ")"
            << (cam ? ", camera replaced" : "") << "\n";
  if (!next->setup->animation_note.empty())
    std::cerr << "vkpick serve: " << next->setup->animation_note << "\n";
  return next->hash;
  // `old` is destroyed here unless requests still hold it; the last of them stops its worker.
}

void Service::count_error(ErrorCode code) {
  ++by_error_[static_cast<std::size_t>(code)];
}

Response Service::error(const json& id, ErrorCode code, const std::string& message) {
  count_error(code);
  return {error_response(id, code, message), http_status(code)};
}

Response Accepted::error(ErrorCode code, const std::string& message) const {
  return service->error(id, code, message);
}

Pending Service::submit(Parsed parsed) {
  ++requests_;
  Pending p;
  p.accepted_ = {this, parsed.id, scene(), Clock::now() + options_.limits.request_timeout};
  if (parsed.error) {
    p.ready_ = p.accepted_.error(parsed.error->code, parsed.error->what());
    return p;
  }
  ++by_op_[static_cast<std::size_t>(parsed.request->op())];
  std::visit(
      [&](auto& op) {
        using O = std::decay_t<decltype(op)>;
        if (shutting_down_ && !O::kAnswersWhileShuttingDown) {
          p.ready_ = p.accepted_.error(ErrorCode::shutting_down, "the service is shutting down");
          return;
        }
        auto submitted = op.submit(p.accepted_);
        if constexpr (std::is_same_v<decltype(submitted), Response>) {
          p.ready_ = std::move(submitted);
        } else if (Response* refused = std::get_if<Response>(&submitted)) {
          p.ready_ = std::move(*refused);
        } else {
          p.future_ = p.accepted_.scene->worker.submit(std::move(std::get<DeviceJob>(submitted)));
          p.operation_ = std::move(op);
        }
      },
      parsed.request->operation);
  return p;
}

Response Pending::wait() {
  return accepted_.service->finish(*this);
}

Response Service::finish(Pending& p) {
  ++responses_;
  if (p.ready_) return std::move(*p.ready_);
  const Accepted& a = p.accepted_;
  // The worker answers expired jobs itself; this bound is for a dispatch that never returns.
  if (p.future_.wait_until(a.deadline + std::chrono::milliseconds(100)) !=
      std::future_status::ready)
    return a.error(ErrorCode::timeout,
                   "no answer from the device within the per-request time (--request-timeout-ms)");
  DeviceResult r = p.future_.get();
  if (const ServiceError* e = r.error()) return a.error(e->code, e->what());
  return std::visit(
      [&](const auto& op) -> Response {
        if constexpr (requires { op.answer(a, std::move(r)); }) {
          return op.answer(a, std::move(r));
        } else {  // answered by its submit: never waits for the device
          return a.error(ErrorCode::internal, "unhandled op");
        }
      },
      p.operation_);
}

}  // namespace vkpick::service
