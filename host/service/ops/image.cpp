// GET /v1/image: the PNG of the frame at a time of the current camera, cast by the frame
// executor on the device worker and coloured by the pictures of `vkpick frames --images`,
// in memory; recent frames' pictures are kept (images.h) (docs/service.md).
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <memory>

#include "service/device_worker.h"
#include "service/images.h"
#include "service/ops/ops.h"
#include "service/service.h"

namespace vkpick::service {

namespace {

const char* kKinds = "shaded, ids, objects or depth";

double parse_time(const std::string& text) {
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end || !std::isfinite(v))
    throw ServiceError(ErrorCode::bad_request, "time '" + text + "' is not a finite number");
  return v;
}

std::uint32_t parse_side(const std::string& name, const std::string& text) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || p != end || (ec != std::errc() && ec != std::errc::result_out_of_range) ||
      v == 0)
    throw ServiceError(ErrorCode::bad_request,
                       name + " '" + text + "' is not a positive whole number");
  if (ec == std::errc::result_out_of_range || v > kMaxImageSide)
    throw ServiceError(
        ErrorCode::too_large,
        name + " " + text + " is past the largest image side, " + std::to_string(kMaxImageSide));
  return static_cast<std::uint32_t>(v);
}

// A frame's four pictures, made in memory as its rows arrive.
class PicturesFrameSink final : public FrameSink {
 public:
  // `keep` holds what `scene` refers to (a moving scene's triangles at the frame's time).
  PicturesFrameSink(const ImageScene& scene, const gpu::View& view,
                    std::shared_ptr<FramePictures> pictures, std::shared_ptr<const void> keep = {})
      : pictures_(std::move(pictures)), keep_(std::move(keep)) {
    std::array<std::vector<std::uint8_t>*, 4> outputs{};
    for (std::size_t i = 0; i < outputs.size(); ++i) outputs[i] = &pictures_->png[i];
    images_ = std::make_unique<FrameImages>(scene, view, kImageKinds, outputs);
  }
  void write_rows(std::uint32_t row0, std::span<const gpu::Hit> hits) override {
    images_->add_rows(row0, hits);
  }
  void commit(const FrameStats&) override { images_->commit(); }

 private:
  std::shared_ptr<FramePictures> pictures_;
  std::shared_ptr<const void> keep_;
  std::unique_ptr<FrameImages> images_;
};

// A moving scene's pictures' data at one time, with the triangles it refers to.
struct ImageSceneAt {
  explicit ImageSceneAt(std::shared_ptr<const Mesh> m)
      : mesh(std::move(m)), images(*mesh, kImageKinds) {}
  std::shared_ptr<const Mesh> mesh;
  ImageScene images;
};

}  // namespace

ImageOp ImageOp::parse(const std::multimap<std::string, std::string>& params) {
  ImageOp q;
  for (const auto& [name, value] : params) {
    if (params.count(name) > 1)
      throw ServiceError(ErrorCode::bad_request,
                         "parameter '" + name + "' is given more than once");
    if (name == "time") {
      q.time = parse_time(value);
    } else if (name == "kind") {
      bool known = false;
      for (ImageKind kind : kImageKinds) {
        if (value == image_kind_name(kind)) {
          q.kind = kind;
          known = true;
        }
      }
      if (!known)
        throw ServiceError(ErrorCode::bad_request, "kind '" + value + "' is not one of " + kKinds);
    } else if (name == "width") {
      q.width = parse_side(name, value);
    } else if (name == "height") {
      q.height = parse_side(name, value);
    } else {
      throw ServiceError(
          ErrorCode::bad_request,
          "unknown parameter '" + name + "' (GET /v1/image takes time, kind, width, height)");
    }
  }
  return q;
}

ImageAnswer Service::image(const ImageOp& q) {
  ++images_;
  ImageAnswer a;
  if (shutting_down_) {
    a.error = error(nullptr, ErrorCode::shutting_down, "the service is shutting down");
    return a;
  }
  const auto [scene, cam] = moment();
  CameraSpec spec = *cam;
  if (q.width) spec.width = *q.width;
  if (q.height) spec.height = *q.height;
  const ImageCache::Key key{cam, q.time, spec.width, spec.height};
  if ((a.pictures = scene->image_cache.find(key))) {
    ++image_cache_hits_;
    a.cached = true;
    return a;
  }
  FrameJob work;
  try {
    work.view = validate(FrameRequest{q.time}, spec);
  } catch (const InputError& e) {
    a.error = error(nullptr, ErrorCode::bad_request, e.what());
    return a;
  }
  auto pictures = std::make_shared<FramePictures>();
  const auto deadline = Clock::now() + options_.limits.request_timeout;
  if (scene->moves()) {
    auto at = std::make_shared<const ImageSceneAt>(scene->mesh_at(q.time));
    work.sink = std::make_unique<PicturesFrameSink>(at->images, work.view, pictures, at);
  } else {
    work.sink = std::make_unique<PicturesFrameSink>(scene->image_scene, work.view, pictures);
  }
  DeviceJob job;
  job.work = std::move(work);
  job.deadline = deadline;
  job.scene_time = q.time;
  std::future<DeviceResult> done = scene->worker.submit(std::move(job));
  if (done.wait_until(deadline + std::chrono::milliseconds(100)) != std::future_status::ready) {
    a.error = error(nullptr, ErrorCode::timeout,
                    "no answer from the device within the per-request time (--request-timeout-ms)");
    return a;
  }
  const DeviceResult r = done.get();
  if (const ServiceError* e = r.error()) {
    a.error = error(nullptr, e->code, e->what());
    return a;
  }
  scene->image_cache.put(key, pictures);
  a.pictures = std::move(pictures);
  return a;
}

}  // namespace vkpick::service
