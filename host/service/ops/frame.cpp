// frame: every pixel cast at a time, written as the NPY file of `vkpick frames` under
// --out-root (docs/service.md).
#include <memory>
#include <vector>

#include "io/npy.h"
#include "service/device_worker.h"
#include "service/ops/ops.h"
#include "service/out_root.h"
#include "service/service.h"

namespace vkpick::service {

using nlohmann::json;

namespace {

// A frame request's NPY file under --out-root, its header already written.
class OutRootFrameSink final : public FrameSink {
 public:
  OutRootFrameSink(OutRoot::File file, bool overwrite)
      : file_(std::move(file)), overwrite_(overwrite) {}
  void write_rows(std::uint32_t, std::span<const gpu::Hit> hits) override {
    file_.write(hits.data(), hits.size_bytes());
  }
  void commit(const FrameStats&) override { file_.commit(overwrite_); }

 private:
  OutRoot::File file_;
  bool overwrite_;
};

}  // namespace

Submitted FrameOp::submit(Accepted& a) {
  const OutRoot* out_root = a.service->out_root();
  if (!out_root)
    return a.error(ErrorCode::forbidden,
                   "frame writing is off: start vkpick serve with --out-root DIR");
  const Service::Moment now = a.service->moment();
  a.scene = now.scene;
  const CameraSpec& cam = *now.camera;
  FrameJob work;
  try {
    work.view = validate(frame, cam);
  } catch (const InputError& e) {
    return a.error(ErrorCode::bad_request, e.what());
  }
  try {
    OutRoot::File file = out_root->create(path, overwrite);
    const std::vector<std::size_t> shape{cam.height, cam.width};
    const std::string header = npy::hits_header(shape);
    file.write(header.data(), header.size());
    work.sink = std::make_unique<OutRootFrameSink>(std::move(file), overwrite);
  } catch (const ServiceError& e) {
    return a.error(e.code, e.what());
  }
  size = {cam.width, cam.height};
  DeviceJob job;
  job.work = std::move(work);
  job.deadline = a.deadline;
  job.scene_time = frame.time;
  return job;
}

Response FrameOp::answer(const Accepted& a, DeviceResult r) const {
  return {json{{"id", a.id},
               {"mesh_hash", a.scene->hash},
               {"path", path},
               {"time", frame.time},
               {"shape", {size.y, size.x}},
               {"pixels", std::uint64_t{size.x} * size.y},
               {"hits", std::get<FrameHits>(r.value).hits}}};
}

}  // namespace vkpick::service
