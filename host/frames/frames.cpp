#include "frames/frames.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <optional>
#include <thread>

#include "frames/frame_schedule.h"
#include "io/npy.h"
#include "frames/work_queue.h"

namespace vkpick {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr int kTileBuffers = 2;  // double buffering: one being cast, one being written

struct Tile {
  std::uint64_t k;
  ViewFrame frame;
  gpu::View view;
  std::uint32_t row0, rows;
  bool first, last;           // the frame's first and last tile
  Clock::time_point started;  // when the frame's first tile began to cast
  double cast_ms;
  std::unique_ptr<gpu::Hit[]> hits;
};

// The writer thread's state for the frame it is writing.
struct OpenFrame {
  std::unique_ptr<npy::HitsWriter> npy;
  std::unique_ptr<FrameImages> images;
  FrameFiles files;
  std::uint64_t hits = 0;
  FrameTiming timing;
};

}  // namespace

FrameRenderer::FrameRenderer(Caster& caster, const Mesh& mesh, const CameraSpec& camera,
                             double fps, FramesConfig config)
    : caster_(caster), mesh_(mesh), camera_(camera), fps_(fps), config_(std::move(config)),
      image_scene_(mesh, config_.images) {}

RunTotals FrameRenderer::render(std::span<const std::uint64_t> frames,
                                const std::function<void(const RenderedFrame&)>& on_frame,
                                const std::function<bool()>& stop) {
  const auto run_start = Clock::now();
  const std::uint32_t w = camera_.width, h = camera_.height;
  const auto tile_rows = static_cast<std::uint32_t>(
      std::clamp<std::uint64_t>(config_.tile_pixels / w, 1, h));
  const std::vector<std::size_t> shape{h, w};

  WorkQueue<std::optional<Tile>> filled;
  WorkQueue<std::unique_ptr<gpu::Hit[]>> empty;
  for (int i = 0; i < kTileBuffers; ++i)
    empty.push(std::make_unique<gpu::Hit[]>(std::size_t(tile_rows) * w));

  RunTotals totals;
  std::exception_ptr writer_error;
  std::atomic<bool> writer_failed{false};

  std::thread writer([&] {
    OpenFrame open;
    while (std::optional<Tile> tile = filled.pop()) {
      if (!writer_failed) {
        try {
          const std::span<const gpu::Hit> hits(tile->hits.get(), std::size_t(tile->rows) * w);
          if (tile->first) {
            open = OpenFrame{};
            open.files = frame_files(tile->k, config_.images);
            std::vector<std::string> image_paths;
            for (const auto& [kind, name] : open.files.images)
              image_paths.push_back((config_.dir / name).string());
            const auto t0 = Clock::now();
            open.npy = std::make_unique<npy::HitsWriter>((config_.dir / open.files.npy).string(), shape);
            open.timing.npy_ms += ms_since(t0);
            if (!config_.images.empty()) {
              const auto t1 = Clock::now();
              open.images = std::make_unique<FrameImages>(image_scene_, tile->view, config_.images, image_paths);
              open.timing.png_ms += ms_since(t1);
            }
          }
          open.timing.cast_ms += tile->cast_ms;
          for (const gpu::Hit& hit : hits) open.hits += hit.prim >= 0;
          auto t0 = Clock::now();
          open.npy->append(hits);
          open.timing.npy_ms += ms_since(t0);
          if (open.images) {
            t0 = Clock::now();
            open.images->add_rows(tile->row0, hits);
            open.timing.png_ms += ms_since(t0);
          }
          if (tile->last) {
            // Pictures first, the NPY file last: --resume trusts a complete NPY file.
            if (open.images) {
              t0 = Clock::now();
              open.images->commit();
              open.timing.png_ms += ms_since(t0);
            }
            t0 = Clock::now();
            open.npy->commit();
            open.timing.npy_ms += ms_since(t0);
            open.timing.ms = ms_since(tile->started);
            totals.npy_s += open.timing.npy_ms / 1000;
            totals.png_s += open.timing.png_ms / 1000;
            totals.frames += 1;
            on_frame(RenderedFrame{tile->k, tile->frame, open.hits, open.files, open.timing});
            open = OpenFrame{};
          }
        } catch (...) {
          writer_error = std::current_exception();
          writer_failed = true;
          open = OpenFrame{};  // removes the frame's temporary files
        }
      }
      empty.push(std::move(tile->hits));
    }
  });

  auto finish_writer = [&] {
    filled.push(std::nullopt);
    writer.join();
  };
  try {
    for (const std::uint64_t k : frames) {
      if (writer_failed || stop()) break;
      const ViewFrame frame = view_frame_at(camera_, frame_time(k, fps_));
      const gpu::View view = make_gpu_view(frame, camera_);
      const auto started = Clock::now();
      for (std::uint32_t row0 = 0; row0 < h && !writer_failed; row0 += tile_rows) {
        const auto t_wait = Clock::now();
        std::unique_ptr<gpu::Hit[]> buffer = empty.pop();
        totals.wait_s += ms_since(t_wait) / 1000;
        const std::uint32_t rows = std::min(tile_rows, h - row0);
        const auto t_cast = Clock::now();
        caster_.cast_frame(view, row0 * w, std::span(buffer.get(), std::size_t(rows) * w));
        const double cast_ms = ms_since(t_cast);
        totals.cast_s += cast_ms / 1000;
        totals.rays += std::uint64_t(rows) * w;
        filled.push(Tile{k, frame, view, row0, rows, row0 == 0, row0 + rows == h, started,
                         cast_ms, std::move(buffer)});
      }
    }
  } catch (...) {
    writer_failed = true;  // the writer drops what is queued and removes its temporary files
    finish_writer();
    throw;
  }
  const auto t_drain = Clock::now();
  finish_writer();
  totals.wait_s += ms_since(t_drain) / 1000;
  if (writer_error) std::rethrow_exception(writer_error);
  totals.wall_s = ms_since(run_start) / 1000;
  return totals;
}

}  // namespace vkpick
