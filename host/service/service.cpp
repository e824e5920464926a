#include "service/service.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "base/errors.h"
#include "cast/scene_caster.h"
#include "io/npy.h"
#include "load/open_scene.h"
#include "requests/executors.h"
#include "requests/pick_output.h"
#include "requests/requests.h"
#include "version.h"

namespace vkpick::service {

using nlohmann::json;

namespace {

// A pick hit object without the pixel-only fields: what a cast ray answers. It comes from
// the same code as `vkpick pick`'s lines, so the two never disagree on a field: a list
// adds hits (and truncated), an any-hit query answers only hit. `slots` are the ray's
// query().slots hits.
json ray_hit_json(const Mesh& mesh, const HitsSpec& spec, std::span<const gpu::Hit> slots) {
  PickRecord rec{};
  rec.hit = slots[0];
  rec.mode = spec.mode;
  if (spec.lists()) {
    const RayHits list = ray_hits(spec, slots);
    rec.hits.assign(list.hits.begin(), list.hits.end());
    rec.truncated = list.truncated;
  }
  json j = pick_to_json(mesh, rec);
  j.erase("pixel");
  j.erase("time");
  j.erase("ray");
  return j;
}

// A frame request's NPY file under --out-root, its header already written.
class OutRootFrameSink final : public FrameSink {
 public:
  OutRootFrameSink(OutRoot::File file, bool overwrite) : file_(std::move(file)), overwrite_(overwrite) {}
  void write_rows(std::uint32_t, std::span<const gpu::Hit> hits) override {
    file_.write(hits.data(), hits.size_bytes());
  }
  void commit(const FrameStats&) override { file_.commit(overwrite_); }

 private:
  OutRoot::File file_;
  bool overwrite_;
};

// A frame's four pictures, made in memory as its rows arrive.
class PicturesFrameSink final : public FrameSink {
 public:
  // `keep` holds what `scene` refers to (a moving scene's triangles at the frame's time).
  PicturesFrameSink(const ImageScene& scene, const gpu::View& view, std::shared_ptr<FramePictures> pictures,
                    std::shared_ptr<const void> keep = {})
      : pictures_(std::move(pictures)), keep_(std::move(keep)) {
    std::array<std::vector<std::uint8_t>*, 4> outputs{};
    for (std::size_t i = 0; i < outputs.size(); ++i) outputs[i] = &pictures_->png[i];
    images_ = std::make_unique<FrameImages>(scene, view, kImageKinds, outputs);
  }
  void write_rows(std::uint32_t row0, std::span<const gpu::Hit> hits) override { images_->add_rows(row0, hits); }
  void commit(const FrameStats&) override { images_->commit(); }

 private:
  std::shared_ptr<FramePictures> pictures_;
  std::shared_ptr<const void> keep_;
  std::unique_ptr<FrameImages> images_;
};

// A moving scene's pictures' data at one time, with the triangles it refers to.
struct ImageSceneAt {
  explicit ImageSceneAt(std::shared_ptr<const Mesh> m) : mesh(std::move(m)), images(*mesh, kImageKinds) {}
  std::shared_ptr<const Mesh> mesh;
  ImageScene images;
};

// The times of a moving scene whose triangles LiveScene::mesh_at keeps: up to 8, as many
// as fit in 8M triangles, and at least 2 (the time being cast and the next).
std::size_t moved_meshes_kept(const Mesh& mesh) {
  const std::size_t fit = (std::size_t{8} << 20) / std::max<std::size_t>(mesh.triangles.size(), 1);
  return std::clamp<std::size_t>(fit, 2, 8);
}

std::string viewport_text(const CameraSpec& c) {
  return std::to_string(c.width) + "x" + std::to_string(c.height);
}

}  // namespace

LiveScene::LiveScene(std::shared_ptr<const SceneSetup> s, const SceneFactory& factory, const Limits& limits,
                     std::function<void()> on_device_gone)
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

Service::Service(SceneSetup scene, CameraSpec camera, SceneFactory make_scene, ServiceOptions options)
    : make_scene_(std::move(make_scene)),
      options_(std::move(options)),
      out_root_(options_.out_root.empty() ? nullptr : std::make_unique<OutRoot>(options_.out_root)),
      started_(Clock::now()),
      scene_(std::make_shared<LiveScene>(std::make_shared<const SceneSetup>(std::move(scene)), make_scene_,
                                         options_.limits, options_.on_device_gone)),
      camera_(std::make_shared<const CameraSpec>(std::move(camera))) {
  scene_->retired = retired_validation_;
}

Service::~Service() {
  begin_shutdown();
  drain();
}

void Service::begin_shutdown() { shutting_down_ = true; }

void Service::drain() { scene()->worker.stop(); }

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

std::string Service::reload(SceneSetup scene, std::optional<CameraSpec> camera) {
  std::lock_guard serial(reload_mu_);
  if (shutting_down_) throw ServiceError(ErrorCode::shutting_down, "the service is shutting down");
  std::shared_ptr<const CameraSpec> cam;
  if (camera) {
    cam = std::make_shared<const CameraSpec>(std::move(*camera));
    if (cam->is_static) view_frame_at(*cam, 0.0);  // throws InputError for a degenerate camera
  }
  // Made and uploaded while the old scene serves; only the swap below is under the lock.
  auto next = std::make_shared<LiveScene>(std::make_shared<const SceneSetup>(std::move(scene)), make_scene_,
                                          options_.limits, options_.on_device_gone);
  next->retired = retired_validation_;
  std::shared_ptr<LiveScene> old;
  {
    std::lock_guard lk(camera_mu_);
    old = std::move(scene_);
    scene_ = next;
    if (cam) camera_ = cam;
  }
  ++reloads_;
  std::cerr << "vkpick serve: scene reloaded: " << next->mesh.source << " (" << next->mesh.triangles.size()
            << " triangles, hash " << next->hash << ")" << (cam ? ", camera replaced" : "") << "\n";
  return next->hash;
  // `old` is destroyed here unless requests still hold it; the last of them stops its worker.
}

void Service::count_error(ErrorCode code) { ++by_error_[static_cast<std::size_t>(code)]; }

Response Service::error(const json& id, ErrorCode code, const std::string& message) {
  count_error(code);
  return {error_response(id, code, message), http_status(code)};
}

Response Service::ok(json body) { return {std::move(body), 200}; }

// Takes p by reference: the response is built from p's id before p moves.
Pending Service::ready(Pending& p, Response r) {
  p.ready_ = std::move(r);
  return std::move(p);
}

namespace {

// A path of a reload request: relative, without "..", and inside the root once symlinks
// are resolved. Returns the resolved path.
std::filesystem::path under_scene_root(const std::filesystem::path& root, const std::string& field,
                                       const std::string& rel) {
  namespace fs = std::filesystem;
  const fs::path p(rel);
  if (rel.empty()) throw ServiceError(ErrorCode::bad_path, "\"" + field + "\" is empty");
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory())
    throw ServiceError(ErrorCode::bad_path, "\"" + field + "\": " + rel + " is absolute; give a path under --scene-root");
  for (const fs::path& part : p)
    if (part == "..") throw ServiceError(ErrorCode::bad_path, "\"" + field + "\": " + rel + " has \"..\"");
  std::error_code ec;
  const fs::path full = fs::weakly_canonical(root / p, ec);
  if (ec) throw ServiceError(ErrorCode::bad_scene, "\"" + field + "\": " + rel + ": " + ec.message());
  const auto [end, _] = std::mismatch(root.begin(), root.end(), full.begin(), full.end());
  if (end != root.end())
    throw ServiceError(ErrorCode::bad_path, "\"" + field + "\": " + rel + " leaves --scene-root (a symbolic link?)");
  if (!fs::is_regular_file(full, ec))
    throw ServiceError(ErrorCode::bad_scene, "\"" + field + "\": " + rel + " is not a file under --scene-root");
  return full;
}

}  // namespace

Response Service::reload_request(std::string_view body) {
  if (options_.scene_root.empty())
    return error(nullptr, ErrorCode::forbidden, "scene reload over HTTP is off: start vkpick serve with --scene-root DIR");
  json j;
  try {
    j = json::parse(body);
  } catch (const json::exception& e) {
    return error(nullptr, ErrorCode::parse_error, std::string("the body is not JSON: ") + e.what());
  }
  json id = j.is_object() && j.contains("id") ? j["id"] : json(nullptr);
  try {
    if (!j.is_object()) throw ServiceError(ErrorCode::bad_request, "the body must be an object {\"mesh\": PATH, \"camera\": ...}");
    for (const auto& [k, v] : j.items())
      if (k != "mesh" && k != "camera" && k != "id" && k != "op")
        throw ServiceError(ErrorCode::bad_request, "unknown field \"" + k + "\" (mesh, camera)");
    if (!j.contains("mesh") || !j["mesh"].is_string())
      throw ServiceError(ErrorCode::bad_request, "\"mesh\" must be a path (a string) under --scene-root");
    std::error_code ec;
    const std::filesystem::path root = std::filesystem::canonical(options_.scene_root, ec);
    if (ec) throw ServiceError(ErrorCode::io_error, "--scene-root " + options_.scene_root + ": " + ec.message());
    const std::string mesh_path = under_scene_root(root, "mesh", j["mesh"].get<std::string>()).string();
    std::optional<CameraSpec> cam;
    SceneSetup setup;
    try {
      if (j.contains("camera") && j["camera"].is_string()) {
        const std::string cam_path = under_scene_root(root, "camera", j["camera"].get<std::string>()).string();
        setup = open_scene(mesh_path, cam_path, options_.animation);
        cam = setup.camera;
      } else {
        setup = open_scene(mesh_path, "", options_.animation);
        if (j.contains("camera") && !j["camera"].is_null()) {
          if (!j["camera"].is_object())
            throw ServiceError(ErrorCode::bad_request, "\"camera\" must be a camera object or a path under --scene-root");
          cam = parse_camera(j["camera"], "the request's \"camera\"");
        }
      }
    } catch (const InputError& e) {
      throw ServiceError(ErrorCode::bad_scene, e.what());
    }
    std::string hash;
    try {
      hash = reload(std::move(setup), std::move(cam));
    } catch (const InputError& e) {
      throw ServiceError(ErrorCode::bad_scene, e.what());
    } catch (const ServiceError&) {
      throw;
    } catch (const std::exception& e) {
      throw ServiceError(ErrorCode::device_error, std::string("the new scene could not be put on the device: ") + e.what());
    }
    const auto s = scene();
    return ok({{"id", id},
               {"mesh_hash", hash},
               {"mesh", {{"source", s->mesh.source}, {"triangles", s->mesh.triangles.size()}, {"hash", hash}}},
               {"camera", camera_to_json(*camera())}});
  } catch (const ServiceError& e) {
    ++failed_reloads_;
    std::cerr << "vkpick serve: scene reload failed, the old scene serves on: " << e.what() << "\n";
    return error(id, e.code, e.what());
  }
}

Pending Service::submit(Parsed parsed) {
  ++requests_;
  Pending p;
  p.service_ = this;
  p.scene_ = scene();
  p.id_ = parsed.id;
  p.deadline_ = Clock::now() + options_.limits.request_timeout;
  if (parsed.error) return ready(p, error(parsed.id, parsed.error->code, parsed.error->what()));
  Request& req = *parsed.request;
  p.op_ = req.op;
  ++by_op_[static_cast<std::size_t>(req.op)];
  // Liveness and introspection stay answerable during shutdown and when the device hangs.
  if (req.op == Op::health) {
    // The HTTP status from the same look at the device as the body's: a recovery that
    // ends in between must not give 200 with "recovering".
    json body = health_json();
    const bool ok = body["status"] == "ok";
    body["id"] = req.id;
    return ready(p, {std::move(body), ok ? 200 : 503});
  }
  if (req.op == Op::info) {
    json body = info_json();
    body["id"] = req.id;
    return ready(p, ok(std::move(body)));
  }
  if (shutting_down_) return ready(p, error(req.id, ErrorCode::shutting_down, "the service is shutting down"));
  switch (req.op) {
    case Op::pick: return submit_pick(std::move(p), std::get<PickRequest>(req.body));
    case Op::cast: return submit_cast(std::move(p), std::get<CastRequest>(req.body), req.cast_time);
    case Op::frame: return submit_frame(std::move(p), std::get<FrameFileRequest>(req.body));
    case Op::select: return submit_select(std::move(p), std::get<SelectRequest>(req.body));
    case Op::camera: {
      auto spec = std::make_shared<const CameraSpec>(std::move(std::get<CameraRequest>(req.body).camera));
      // A static camera that is degenerate (eye at the look-at point, up along the view)
      // is so at every time: refuse it now rather than on every pick.
      if (spec->is_static) {
        try {
          view_frame_at(*spec, 0.0);
        } catch (const InputError& e) {
          return ready(p, error(req.id, ErrorCode::bad_request, e.what()));
        }
      }
      {
        std::lock_guard lk(camera_mu_);
        camera_ = spec;
      }
      std::cerr << "vkpick serve: camera replaced (" << viewport_text(*spec) << ")\n";
      return ready(p, ok({{"id", req.id}, {"camera", camera_to_json(*spec)}}));
    }
    case Op::shutdown: {
      std::cerr << "vkpick serve: shutdown requested\n";
      begin_shutdown();
      if (options_.on_shutdown) options_.on_shutdown();
      return ready(p, ok({{"id", req.id}, {"shutting_down", true}}));
    }
    default: break;
  }
  return ready(p, error(req.id, ErrorCode::internal, "unhandled op"));
}

Pending Service::submit_pick(Pending p, PickRequest& req) {
  std::shared_ptr<const CameraSpec> cam;
  {
    std::lock_guard lk(camera_mu_);  // the scene and camera of one moment
    p.scene_ = scene_;
    cam = camera_;
  }
  try {
    p.view_ = validate(req, *cam);
  } catch (const PixelOutsideViewport& e) {
    return ready(p, error(p.id_, ErrorCode::out_of_viewport, e.worded("pixels[" + std::to_string(e.index) + "]")));
  } catch (const InputError& e) {
    return ready(p, error(p.id_, ErrorCode::bad_request, e.what()));
  }
  DeviceJob job;
  job.kind = DeviceJob::Kind::pixels;
  job.view = p.view_;
  job.pick.pixels = req.pixels;
  job.pick.hits = req.hits;
  job.deadline = p.deadline_;
  job.scene_time = req.time;
  p.mesh_ = p.scene_->mesh_at(req.time);
  p.pick_ = std::move(req);
  p.future_ = p.scene_->worker.submit(std::move(job));
  return p;
}

Pending Service::submit_select(Pending p, SelectRequest& req) {
  std::shared_ptr<const CameraSpec> cam;
  {
    std::lock_guard lk(camera_mu_);  // the scene and camera of one moment
    p.scene_ = scene_;
    cam = camera_;
  }
  DeviceJob job;
  try {
    job.area = validate(req, *cam);
  } catch (const RegionOutsideViewport& e) {
    return ready(p, error(p.id_, ErrorCode::out_of_viewport, e.what()));
  } catch (const InputError& e) {
    return ready(p, error(p.id_, ErrorCode::bad_request, e.what()));
  }
  job.kind = DeviceJob::Kind::select;
  job.view = job.area.view;
  job.scene_time = req.time;
  p.mesh_ = p.scene_->mesh_at(req.time);
  job.select = std::move(req);
  job.triangle_object = p.scene_->mesh.triangle_object;  // the job's scene outlives it
  job.deadline = p.deadline_;
  p.future_ = p.scene_->worker.submit(std::move(job));
  return p;
}

Pending Service::submit_cast(Pending p, CastRequest& req, double time) {
  DeviceJob job;
  job.kind = DeviceJob::Kind::rays;
  job.scene_time = time;
  p.mesh_ = p.scene_->mesh_at(time);
  p.cast_hits_ = req.hits;
  job.cast = std::move(req);
  job.deadline = p.deadline_;
  p.future_ = p.scene_->worker.submit(std::move(job));
  return p;
}

Pending Service::submit_frame(Pending p, FrameFileRequest& req) {
  if (!out_root_)
    return ready(p, error(p.id_, ErrorCode::forbidden,
                                     "frame writing is off: start vkpick serve with --out-root DIR"));
  std::shared_ptr<const CameraSpec> cam;
  {
    std::lock_guard lk(camera_mu_);
    p.scene_ = scene_;
    cam = camera_;
  }
  gpu::View view;
  try {
    view = validate(req.frame, *cam);
  } catch (const InputError& e) {
    return ready(p, error(p.id_, ErrorCode::bad_request, e.what()));
  }
  std::unique_ptr<FrameSink> sink;
  try {
    OutRoot::File file = out_root_->create(req.path, req.overwrite);
    const std::vector<std::size_t> shape{cam->height, cam->width};
    const std::string header = npy::hits_header(shape);
    file.write(header.data(), header.size());
    sink = std::make_unique<OutRootFrameSink>(std::move(file), req.overwrite);
  } catch (const ServiceError& e) {
    return ready(p, error(p.id_, e.code, e.what()));
  }
  p.view_ = view;
  p.time_ = req.frame.time;
  p.path_ = req.path;
  p.size_ = {cam->width, cam->height};
  DeviceJob job;
  job.kind = DeviceJob::Kind::frame;
  job.view = p.view_;
  job.deadline = p.deadline_;
  job.scene_time = req.frame.time;
  job.sink = std::move(sink);
  p.future_ = p.scene_->worker.submit(std::move(job));
  return p;
}

ImageAnswer Service::image(const ImageQuery& q) {
  ++images_;
  ImageAnswer a;
  if (shutting_down_) {
    a.error = error(nullptr, ErrorCode::shutting_down, "the service is shutting down");
    return a;
  }
  std::shared_ptr<const CameraSpec> cam;
  std::shared_ptr<LiveScene> scene;
  {
    std::lock_guard lk(camera_mu_);
    scene = scene_;
    cam = camera_;
  }
  CameraSpec spec = *cam;
  if (q.width) spec.width = *q.width;
  if (q.height) spec.height = *q.height;
  const ImageCache::Key key{cam, q.time, spec.width, spec.height};
  if ((a.pictures = scene->image_cache.find(key))) {
    ++image_cache_hits_;
    a.cached = true;
    return a;
  }
  gpu::View view;
  try {
    view = validate(FrameRequest{q.time}, spec);
  } catch (const InputError& e) {
    a.error = error(nullptr, ErrorCode::bad_request, e.what());
    return a;
  }
  auto pictures = std::make_shared<FramePictures>();
  const auto deadline = Clock::now() + options_.limits.request_timeout;
  DeviceJob job;
  job.kind = DeviceJob::Kind::frame;
  job.view = view;
  job.deadline = deadline;
  job.scene_time = q.time;
  if (scene->moves()) {
    auto at = std::make_shared<const ImageSceneAt>(scene->mesh_at(q.time));
    job.sink = std::make_unique<PicturesFrameSink>(at->images, view, pictures, at);
  } else {
    job.sink = std::make_unique<PicturesFrameSink>(scene->image_scene, view, pictures);
  }
  std::future<DeviceResult> done = scene->worker.submit(std::move(job));
  if (done.wait_until(deadline + std::chrono::milliseconds(100)) != std::future_status::ready) {
    a.error = error(nullptr, ErrorCode::timeout,
                    "no answer from the device within the per-request time (--request-timeout-ms)");
    return a;
  }
  DeviceResult r = done.get();
  if (r.error) {
    a.error = error(nullptr, r.error->code, r.error->what());
    return a;
  }
  scene->image_cache.put(key, pictures);
  a.pictures = std::move(pictures);
  return a;
}

Response Pending::wait() { return service_->finish(*this); }

Response Service::finish(Pending& p) {
  if (p.ready_) {
    ++responses_;
    return std::move(*p.ready_);
  }
  ++responses_;
  // The worker answers expired jobs itself; this bound is for a dispatch that never returns.
  if (p.future_.wait_until(p.deadline_ + std::chrono::milliseconds(100)) != std::future_status::ready)
    return error(p.id_, ErrorCode::timeout,
                 "no answer from the device within the per-request time (--request-timeout-ms)");
  DeviceResult r = p.future_.get();
  if (r.error) return error(p.id_, r.error->code, r.error->what());
  json hits = json::array();
  const LiveScene& scene = *p.scene_;
  switch (p.op_) {
    case Op::pick:
      for (const PickRecord& rec : pick_records(p.view_, p.pick_, r.hits))
        hits.push_back(pick_to_json(*p.mesh_, rec));
      return ok({{"id", p.id_}, {"mesh_hash", scene.hash}, {"hits", std::move(hits)}});
    case Op::cast:
    {
      const std::size_t slots = p.cast_hits_.query().slots;
      for (std::size_t i = 0; i + slots <= r.hits.size(); i += slots)
        hits.push_back(ray_hit_json(*p.mesh_, p.cast_hits_, std::span<const gpu::Hit>(r.hits).subspan(i, slots)));
    }
      return ok({{"id", p.id_}, {"mesh_hash", scene.hash}, {"hits", std::move(hits)}});
    case Op::select: {
      json body = selection_to_json(*p.mesh_, r.selection);
      body["id"] = p.id_;
      body["mesh_hash"] = scene.hash;
      return ok(std::move(body));
    }
    case Op::frame:
      return ok({{"id", p.id_},
                 {"mesh_hash", scene.hash},
                 {"path", p.path_},
                 {"time", p.time_},
                 {"shape", {p.size_.y, p.size_.x}},
                 {"pixels", std::uint64_t{p.size_.x} * p.size_.y},
                 {"hits", r.hit_count}});
    default:
      return error(p.id_, ErrorCode::internal, "unhandled op");
  }
}

json Service::health_json() const {
  const auto scene = this->scene();
  const DeviceStatus d = scene->worker.status();
  const bool stalled = d.busy_s * 1000.0 >= double(options_.limits.request_timeout.count());
  const char* status = d.state == DeviceState::recovering ? "recovering"
                       : d.lost                              ? "device_lost"
                       : stalled ? "stalled" : shutting_down_ ? "shutting_down" : "ok";
  return {{"status", status},
          {"uptime_s", std::chrono::duration<double>(Clock::now() - started_).count()},
          {"queued", d.queued},
          {"mesh_hash", scene->hash},
          {"device",
           {{"name", scene->worker.device_name()},
            {"lost", d.lost},
            {"recovering", d.state == DeviceState::recovering},
            {"recoveries", d.recoveries},
            {"failed_recoveries", d.failed_recoveries},
            {"busy_s", d.busy_s},
            {"out_of_device_memory", d.out_of_device_memory},
            {"errors", d.device_errors},
            {"last_error", d.last_error.empty() ? json(nullptr) : json(d.last_error)}}}};
}

json Service::info_json() const {
  std::shared_ptr<LiveScene> scene;
  std::shared_ptr<const CameraSpec> cam;
  {
    std::lock_guard lk(camera_mu_);
    scene = scene_;
    cam = camera_;
  }
  const Mesh& mesh_ = scene->mesh;
  const DeviceStatus d = scene->worker.status();
  const Limits& l = options_.limits;
  json requests = json::object();
  for (std::size_t op = 0; op < kOps; ++op) requests[op_name(static_cast<Op>(op))] = by_op_[op].load();
  json errors = json::object();
  for (std::size_t c = 0; c < kErrorCodes; ++c)
    if (const auto n = by_error_[c].load(); n > 0) errors[code_name(static_cast<ErrorCode>(c))] = n;
  std::size_t objects = mesh_.object_names.size();
  const Bounds& b = scene->bounds;
  // The animation --animation chose (null for none, or a mesh without animations) among
  // the file's: what the scene plays; a reload keeps the choice.
  json animation = nullptr, animations = json::array();
  if (const auto& motion = scene->setup->motion) {
    const auto& all = motion->graph().animations;
    for (std::size_t i = 0; i < all.size(); ++i)
      animations.push_back({{"index", i}, {"name", all[i].name}, {"duration", all[i].duration}});
    if (motion->animation_index()) animation = *motion->animation_index();
  }
  return {{"version", VKPICK_VERSION},
          {"mesh_hash", scene->hash},
          {"device",
           {{"name", scene->worker.device_name()},
            {"backend", name_of(options_.backend)},
            {"accel", name_of(options_.accel)},
            {"lost", d.lost},
            {"scene_build_ms", d.scene_build_ms < 0 ? json(nullptr) : json(d.scene_build_ms)}}},
          {"mesh",
           {{"source", mesh_.source},
            {"triangles", mesh_.triangles.size()},
            {"objects", objects},
            {"hash", scene->hash},
            {"moves", scene->moves()},
            {"duration", scene->moves() ? json(scene->setup->motion->duration()) : json(nullptr)},
            {"bounds", {{"min", {b.lo.x, b.lo.y, b.lo.z}}, {"max", {b.hi.x, b.hi.y, b.hi.z}}}},
            {"animation", animation},
            {"animations", animations}}},
          {"camera", camera_to_json(*cam)},
          {"scene_root", options_.scene_root.empty() ? json(nullptr) : json(options_.scene_root)},
          {"reloads", {{"done", reloads_.load()}, {"failed", failed_reloads_.load()}}},
          {"out_root", options_.out_root.empty() ? json(nullptr) : json(options_.out_root)},
          {"limits",
           {{"max_request_bytes", l.max_request_bytes},
            {"max_rays", l.max_rays},
            {"max_connections", l.max_connections},
            {"max_pending", l.max_pending},
            {"request_timeout_ms", l.request_timeout.count()},
            {"batch_window_us", l.batch_window.count()},
            {"max_batch_rays", l.max_batch_rays}}},
          {"uptime_s", std::chrono::duration<double>(Clock::now() - started_).count()},
          {"counters",
           {{"requests", requests_.load()},
            {"responses", responses_.load()},
            {"by_op", requests},
            {"errors", errors},
            {"batches", d.batches},
            {"batched_requests", d.batched_jobs},
            {"largest_batch", d.largest_batch},
            {"dispatches", d.dispatches},
            {"rays", d.rays},
            {"frames", d.frames},
            {"images", images_.load()},
            {"image_cache_hits", image_cache_hits_.load()},
            {"queued", d.queued}}}};
}

}  // namespace vkpick::service
