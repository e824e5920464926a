// The frames of `vkpick frames`: the selected frames run through the frame executor
// (frames/frame_executor.h) into each frame's files, its NPY file and pictures. A frame's
// files are committed (pictures first, the NPY file last, each renamed into place) before
// the next frame's are opened, so a complete NPY file means a complete frame.
#ifndef VKPICK_HOST_FRAMES_H
#define VKPICK_HOST_FRAMES_H

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <vector>

#include "cast/caster.h"
#include "frames/frame_executor.h"
#include "frames/frame_images.h"
#include "frames/frames_manifest.h"
#include "scene/camera.h"
#include "scene/mesh.h"

namespace vkpick {

struct FramesConfig {
  std::filesystem::path dir;
  std::vector<ImageKind> images;
  std::uint64_t tile_pixels = kDefaultTilePixels;  // rounded to whole rows, at least one
  // The first `layers` hits of each pixel: NPY files of shape (h, w, layers) when more
  // than one (layer 0 is the nearest hit, the (h, w) file's), pictures from layer 0.
  std::uint32_t layers = 1;
};

// A frame's NPY shape: (height, width), or (height, width, layers) for more than one layer.
std::vector<std::size_t> frame_npy_shape(const CameraSpec& camera, std::uint32_t layers);

// One frame with every file in place.
struct RenderedFrame {
  std::uint64_t k;
  ViewFrame frame;
  std::uint64_t hits;  // pixels with a hit
  FrameFiles files;
  FrameTiming timing;
};

// Seconds, summed over the run. cast is the device's share; npy and png the writer
// thread's; wait is how long the casting thread sat idle for a free buffer (the part of
// the host's work that did not overlap the device's).
struct RunTotals {
  std::uint64_t frames = 0, rays = 0;
  double wall_s = 0, cast_s = 0, npy_s = 0, png_s = 0, wait_s = 0;
};

class FrameRenderer {
 public:
  FrameRenderer(Caster& caster, const Mesh& mesh, const CameraSpec& camera, double fps,
                FramesConfig config);

  // Renders the frames in the given order. on_frame runs on the executor's writer thread
  // when a frame's files are in place; stop is asked before each frame starts, so a frame
  // once started is always finished. A failure on either thread stops both and is rethrown.
  RunTotals render(std::span<const std::uint64_t> frames,
                   const std::function<void(const RenderedFrame&)>& on_frame,
                   const std::function<bool()>& stop);

 private:
  Caster& caster_;
  const CameraSpec& camera_;
  double fps_;
  FramesConfig config_;
  ImageScene image_scene_;
};

}  // namespace vkpick

#endif  // VKPICK_HOST_FRAMES_H
