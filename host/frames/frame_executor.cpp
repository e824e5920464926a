#include "frames/frame_executor.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <optional>
#include <thread>

#include "frames/work_queue.h"

namespace vkpick {

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kTileBuffers = 2;  // double buffering: one being cast, one being written

struct Tile {
  std::size_t frame;
  gpu::View view;
  std::uint32_t row0, rows;
  bool first, last;           // the frame's first and last tile
  Clock::time_point started;  // when the frame's first tile began to cast
  double cast_ms;
  std::unique_ptr<gpu::Hit[]> hits;
};

}  // namespace

FrameRunTotals execute_frames(Caster& caster, std::uint64_t tile_pixels, const FrameWork& work) {
  const auto run_start = Clock::now();
  const std::uint32_t w = work.size.x, h = work.size.y;
  const std::uint32_t slots = work.query.slots;
  // K slots a pixel: K times fewer rows a tile, so a tile's memory stays tile_pixels hits.
  const auto tile_rows = static_cast<std::uint32_t>(
      std::clamp<std::uint64_t>(tile_pixels / (std::uint64_t(w) * slots), 1, h));

  WorkQueue<std::optional<Tile>> filled;
  WorkQueue<std::unique_ptr<gpu::Hit[]>> empty;
  for (int i = 0; i < kTileBuffers; ++i)
    empty.push(std::make_unique<gpu::Hit[]>(std::size_t(tile_rows) * w * slots));

  FrameRunTotals totals;
  std::exception_ptr writer_error;
  std::atomic<bool> writer_failed{false};

  std::thread writer([&] {
    std::unique_ptr<FrameSink> sink;
    FrameStats stats;
    while (std::optional<Tile> tile = filled.pop()) {
      if (!writer_failed) {
        try {
          const std::span<const gpu::Hit> hits(tile->hits.get(),
                                               std::size_t(tile->rows) * w * slots);
          if (tile->first) {
            sink = work.open(tile->frame, tile->view);
            stats = FrameStats{0, 0, tile->started};
          }
          stats.cast_ms += tile->cast_ms;
          for (std::size_t p = 0; p < hits.size(); p += slots) stats.hits += hits[p].prim >= 0;
          sink->write_rows(tile->row0, hits);
          if (tile->last) {
            sink->commit(stats);
            sink.reset();
            totals.frames += 1;
            totals.hits += stats.hits;
          }
        } catch (...) {
          writer_error = std::current_exception();
          writer_failed = true;
          sink.reset();  // leaves nothing of the frame behind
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
    for (std::size_t i = 0; i < work.count; ++i) {
      if (writer_failed || (work.stop && work.stop())) break;
      const gpu::View view = work.view(i);
      const auto started = Clock::now();
      for (std::uint32_t row0 = 0; row0 < h && !writer_failed; row0 += tile_rows) {
        const auto t_wait = Clock::now();
        std::unique_ptr<gpu::Hit[]> buffer = empty.pop();
        totals.wait_s += ms_since(t_wait) / 1000;
        const std::uint32_t rows = std::min(tile_rows, h - row0);
        const bool last = row0 + rows == h;
        const auto t_cast = Clock::now();
        caster.query_frame(work.query, view, row0 * w,
                           std::span(buffer.get(), std::size_t(rows) * w * slots));
        const double cast_ms = ms_since(t_cast);
        totals.cast_s += cast_ms / 1000;
        totals.rays += std::uint64_t(rows) * w;
        filled.push(
            Tile{i, view, row0, rows, row0 == 0, last, started, cast_ms, std::move(buffer)});
        if (work.after_tile) work.after_tile(std::uint64_t(rows) * w, last);
      }
    }
  } catch (...) {
    writer_failed = true;  // the writer drops what is queued and its sink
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
