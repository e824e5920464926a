#include "frames/frames.h"

#include <chrono>
#include <memory>

#include "frames/frame_schedule.h"
#include "io/npy.h"

namespace vkpick {

namespace {

using Clock = std::chrono::steady_clock;

// One frame's files in --out: the NPY file and the pictures, timed apart.
class FrameFilesSink final : public FrameSink {
 public:
  using Done = std::function<void(const FrameFilesSink&, const FrameStats&)>;

  FrameFilesSink(const FramesConfig& config, const ImageScene& scene, std::uint64_t k,
                 const ViewFrame& frame, const gpu::View& view, Done done)
      : k(k),
        frame(frame),
        files(frame_files(k, config.images)),
        done_(std::move(done)),
        layers_(config.layers) {
    std::vector<std::string> image_paths;
    for (const auto& [kind, name] : files.images)
      image_paths.push_back((config.dir / name).string());
    const auto t0 = Clock::now();
    std::vector<std::size_t> shape{view.size.y, view.size.x};
    if (layers_ > 1) shape.push_back(layers_);
    npy_ = std::make_unique<npy::HitsWriter>((config.dir / files.npy).string(), std::move(shape));
    timing.npy_ms += ms_since(t0);
    if (!config.images.empty()) {
      const auto t1 = Clock::now();
      images_ = std::make_unique<FrameImages>(scene, view, config.images, image_paths);
      timing.png_ms += ms_since(t1);
    }
  }

  void write_rows(std::uint32_t row0, std::span<const gpu::Hit> hits) override {
    auto t0 = Clock::now();
    npy_->append(hits);
    timing.npy_ms += ms_since(t0);
    if (images_) {
      t0 = Clock::now();
      if (layers_ == 1) {
        images_->add_rows(row0, hits);
      } else {
        // The pictures show layer 0, the nearest hit.
        nearest_.resize(hits.size() / layers_);
        for (std::size_t p = 0; p < nearest_.size(); ++p) nearest_[p] = hits[p * layers_];
        images_->add_rows(row0, nearest_);
      }
      timing.png_ms += ms_since(t0);
    }
  }

  void commit(const FrameStats& stats) override {
    // Pictures first, the NPY file last: --resume trusts a complete NPY file.
    if (images_) {
      const auto t0 = Clock::now();
      images_->commit();
      timing.png_ms += ms_since(t0);
    }
    const auto t0 = Clock::now();
    npy_->commit();
    timing.npy_ms += ms_since(t0);
    timing.cast_ms = stats.cast_ms;
    timing.ms = ms_since(stats.started);
    done_(*this, stats);
  }

  const std::uint64_t k;
  const ViewFrame frame;
  const FrameFiles files;
  FrameTiming timing;

 private:
  Done done_;
  std::uint32_t layers_;
  std::vector<gpu::Hit> nearest_;  // a tile's layer 0, for the pictures
  std::unique_ptr<npy::HitsWriter> npy_;
  std::unique_ptr<FrameImages> images_;
};

}  // namespace

std::vector<std::size_t> frame_npy_shape(const CameraSpec& camera, std::uint32_t layers) {
  std::vector<std::size_t> shape{camera.height, camera.width};
  if (layers > 1) shape.push_back(layers);
  return shape;
}

FrameRenderer::FrameRenderer(Caster& caster, const Mesh& mesh, const CameraSpec& camera, double fps,
                             FramesConfig config)
    : caster_(caster),
      camera_(camera),
      fps_(fps),
      config_(std::move(config)),
      image_scene_(mesh, config_.images) {}

RunTotals FrameRenderer::render(std::span<const std::uint64_t> frames,
                                const std::function<void(const RenderedFrame&)>& on_frame,
                                const std::function<bool()>& stop) {
  RunTotals totals;
  FrameWork work;
  work.count = frames.size();
  work.size = {camera_.width, camera_.height};
  work.query = config_.layers > 1 ? Query::hits(config_.layers) : Query::nearest();
  // Asked on both threads (the view to cast, the frame to record): cheap and the same.
  auto frame_at = [&](std::size_t i) {
    return view_frame_at(camera_, frame_time(frames[i], fps_));
  };
  work.view = [&](std::size_t i) { return make_gpu_view(frame_at(i), camera_); };
  const FrameFilesSink::Done done = [&](const FrameFilesSink& sink, const FrameStats& stats) {
    totals.npy_s += sink.timing.npy_ms / 1000;
    totals.png_s += sink.timing.png_ms / 1000;
    on_frame(RenderedFrame{sink.k, sink.frame, stats.hits, sink.files, sink.timing});
  };
  work.open = [&](std::size_t i, const gpu::View& view) {
    return std::make_unique<FrameFilesSink>(config_, image_scene_, frames[i], frame_at(i), view,
                                            done);
  };
  work.stop = stop;
  const FrameRunTotals run = execute_frames(caster_, config_.tile_pixels, work);
  totals.frames = run.frames;
  totals.rays = run.rays;
  totals.wall_s = run.wall_s;
  totals.cast_s = run.cast_s;
  totals.wait_s = run.wait_s;
  return totals;
}

}  // namespace vkpick
