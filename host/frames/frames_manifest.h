// frames.json, the manifest of a run of `vkpick frames` (docs/frames.md):
//   {"mesh": {"path", "triangles", "hash"}, "camera": {the camera file}, "fps": F,
//    "npy": {"dtype", "shape"}, "layers" (--layers K > 1 only), "selection": {...}, "frames":
//    [...], "run": {...}}
// with one entry per written frame, ascending k: k, tau, eye, at, x, y, z, view (4x4,
// row-major), hits, npy (the file, relative to the manifest's folder), images, ms and
// ms_parts. An animated scene adds "animation" {index, name, duration, channels} to the
// header and "nodes" [{node, name, world}] (each moving node's world matrix) to each frame
// (cli_frames.cpp). Everything but the timings (ms, ms_parts, run) is deterministic.
#ifndef VKPICK_HOST_FRAMES_MANIFEST_H
#define VKPICK_HOST_FRAMES_MANIFEST_H

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "frames/frame_images.h"
#include "scene/camera.h"
#include "scene/mesh.h"

namespace vkpick {

// The files of frame k, named relative to the output folder: frame_%05d.npy and
// frame_%05d.<kind>.png.
struct FrameFiles {
  std::string npy;
  std::vector<std::pair<ImageKind, std::string>> images;
};
FrameFiles frame_files(std::uint64_t k, std::span<const ImageKind> kinds);

// Where a frame's time went, in milliseconds. ms runs from the start of its cast to its
// last file in place; cast is the device's share, npy and png the host's (on the writer
// thread, overlapped with the next frame's cast).
struct FrameTiming {
  double ms = 0, cast_ms = 0, npy_ms = 0, png_ms = 0;
};

// Everything but the frames: what identifies the animation, and the frames' NPY shape
// (with layers > 1, `vkpick frames --layers`: (h, w, layers) and "layers": K).
nlohmann::json manifest_header(const std::string& mesh_path, const Mesh& mesh,
                               const CameraSpec& camera, double fps, std::uint32_t layers = 1);

// Milliseconds rounded to the microsecond, as the manifest records timings.
double round_ms(double ms);

nlohmann::json frame_entry(std::uint64_t k, const ViewFrame& frame, std::uint64_t hits,
                           const FrameFiles& files, const FrameTiming& timing);

class FramesManifest {
 public:
  explicit FramesManifest(nlohmann::json header);
  // Reads a manifest; InputError naming the file when it is not one.
  static FramesManifest read(const std::string& path);

  const nlohmann::json& header() const { return header_; }
  nlohmann::json& header() { return header_; }
  const std::map<std::uint64_t, nlohmann::json>& frames() const { return frames_; }
  const nlohmann::json* frame(std::uint64_t k) const;
  void set_frame(nlohmann::json entry);  // replaces any entry with the same k
  void erase_frame(std::uint64_t k);
  void set_run(nlohmann::json run) { run_ = std::move(run); }

  nlohmann::json to_json() const;
  void write(const std::string& path) const;  // atomically

 private:
  nlohmann::json header_;
  std::map<std::uint64_t, nlohmann::json> frames_;
  nlohmann::json run_;
};

// Why two manifests do not describe the same animation (mesh, camera, --animation, fps) with frames
// of the same NPY shape (--layers), or "" when they do: what --resume and merging require.
std::string header_mismatch(const nlohmann::json& a, const nlohmann::json& b);

// The NPY shape, (height, width) or (height, width, layers), a manifest's frames have.
std::vector<std::size_t> manifest_frame_shape(const nlohmann::json& header,
                                              const std::string& origin);

struct MergeResult {
  FramesManifest manifest;
  std::uint64_t animation_frames = 0;  // frames the whole animation has
  std::vector<std::uint64_t> missing;  // frames of the animation no manifest has
};

// Joins the manifests of the shards of one animation into one whose file names are
// relative to out_path's folder. Throws InputError when a manifest cannot be read,
// describes another animation, names a frame twice, or names an NPY file that is missing
// or incomplete.
MergeResult merge_manifests(std::span<const std::string> paths, const std::string& out_path);

}  // namespace vkpick

#endif  // VKPICK_HOST_FRAMES_MANIFEST_H
