// The one frame executor: every pixel of a frame cast in row tiles (about tile_pixels hits
// per Caster::query_frame call, whole rows, at least one) and streamed to the frame's sink,
// so host memory stays a few tiles whatever the viewport. `vkpick frames` runs it over many
// frames into NPY files and pictures; the service over one frame into an --out-root file.
//
// Two threads and two tile buffers: the calling thread owns the Caster and casts tile
// i + 1 (of this frame or the next) while a writer thread hands tile i to its sink. A
// frame's sink is committed before the next frame's is opened.
#ifndef VKPICK_HOST_FRAME_EXECUTOR_H
#define VKPICK_HOST_FRAME_EXECUTOR_H

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include "cast/caster.h"
#include "cast/query.h"
#include "shared/types.h"

namespace vkpick {

inline constexpr std::uint64_t kDefaultTilePixels = std::uint64_t{1} << 20;

// Milliseconds since t0 on the steady clock (the frames' timings).
inline double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// What a frame's executor knows when its sink commits.
struct FrameStats {
  std::uint64_t hits = 0;                           // pixels with a hit (in their first slot)
  double cast_ms = 0;                               // the device's share
  std::chrono::steady_clock::time_point started{};  // when its first tile began to cast
};

// Where a frame's hits go: rows in order, top first, then commit once. Called on the
// writer thread. A sink destroyed without commit (a failure, a stop) leaves nothing behind.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  // Rows row0 .. row0 + hits.size() / (width * slots) - 1 of the frame, row-major, with
  // the run's query().slots hits per pixel (FrameWork::query; one for the nearest hit).
  virtual void write_rows(std::uint32_t row0, std::span<const gpu::Hit> hits) = 0;
  virtual void commit(const FrameStats& stats) = 0;
};

// The frames of one run, by index 0 .. count - 1, all of one viewport.
struct FrameWork {
  std::size_t count = 0;
  glm::uvec2 size{};  // the viewport, width x height
  // What each pixel answers: the nearest hit, or the first K hits (K slots a pixel, the
  // layers of `vkpick frames --layers`). A tile then holds about tile_pixels hits, not rays.
  Query query = Query::nearest();
  // The frame's view (validated); on the casting thread, when the frame starts.
  std::function<gpu::View(std::size_t i)> view;
  // The frame's sink; on the writer thread, before its first rows.
  std::function<std::unique_ptr<FrameSink>(std::size_t i, const gpu::View& view)> open;
  // Asked on the casting thread before each frame starts (a started frame is finished).
  // Optional.
  std::function<bool()> stop;
  // On the casting thread after each tile is cast (`last`: the frame's last); it may
  // throw to abandon the run (the frame's sink is then dropped uncommitted). Optional.
  std::function<void(std::uint64_t pixels, bool last)> after_tile;
};

// Seconds, summed over the run. cast is the device's share; wait is how long the casting
// thread sat idle for a free buffer (the sinks' work that did not overlap the device's).
struct FrameRunTotals {
  std::uint64_t frames = 0, rays = 0, hits = 0;
  double wall_s = 0, cast_s = 0, wait_s = 0;
};

// Runs the frames in index order. A failure on either thread (a cast, a sink, a hook)
// stops both and is rethrown.
FrameRunTotals execute_frames(Caster& caster, std::uint64_t tile_pixels, const FrameWork& work);

}  // namespace vkpick

#endif  // VKPICK_HOST_FRAME_EXECUTOR_H
