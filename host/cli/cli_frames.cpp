// `vkpick frames`: the nearest hit under every pixel of every frame of the camera
// animation, as NPY files, a frames.json manifest and optional PNG pictures (docs/frames.md).
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>

#include "base/errors.h"
#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "cli/cli_definition.h"
#include "frames/frame_images.h"
#include "frames/frame_schedule.h"
#include "frames/frames.h"
#include "frames/frames_manifest.h"
#include "frames/progress.h"
#include "frames/signals.h"
#include "io/atomic_file.h"
#include "io/npy.h"
#include "requests/requests.h"

namespace vkpick::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct FramesOptions {
  SceneOptions scene;
  double fps = kDefaultFps;
  std::string out;
  std::string frames;
  std::string shard = "0/1";
  std::string images;
  bool resume = false;
  bool quiet = false;
  std::uint64_t tile_pixels = kDefaultTilePixels;
  std::uint64_t layers = 1;
};

// A large manifest is rewritten at most this often (and always at the end), so long runs
// do not spend their time rewriting it; a frame whose entry was not yet written is
// rendered again by --resume.
constexpr std::size_t kManifestEveryFrameUpTo = 1000;
constexpr double kManifestMinInterval_s = 1.0;

// Creates DIR, or accepts an existing one when it is empty or --resume is given. Bad
// input (exit 2) when it cannot be used.
void prepare_out_dir(const fs::path& dir, bool resume) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw InputError("--out " + dir.string() + " exists and is not a folder");
    if (!resume && !fs::is_empty(dir, ec))
      throw InputError("--out " + dir.string() +
                       " is not empty (pass --resume to finish an earlier "
                       "run there, or choose another folder)");
  } else if (!fs::create_directories(dir, ec)) {
    throw InputError("cannot create --out " + dir.string() + ": " + ec.message());
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw InputError("--out " + dir.string() + " is not writable");
}

// Temporary files a killed run left behind (frame_*.tmp.PID, frames.json.tmp.PID) whose
// process is gone.
void remove_stale_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    long pid = 0;
    if (!is_temporary_name(name, &pid)) continue;
    if (name.rfind("frame_", 0) != 0 && name.rfind("frames.json", 0) != 0) continue;
    if (pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) == 0) continue;  // still running
    fs::remove(entry.path(), ec);
  }
}

bool frame_is_complete(const fs::path& dir, const json& entry, std::span<const std::size_t> shape,
                       std::span<const ImageKind> kinds) {
  if (!npy::is_complete_hits_file((dir / entry["npy"].get<std::string>()).string(), shape))
    return false;
  for (ImageKind kind : kinds) {
    const std::string name = image_kind_name(kind);
    if (!entry.contains("images") || !entry["images"].contains(name)) return false;
    std::error_code ec;
    if (!fs::is_regular_file(dir / entry["images"][name].get<std::string>(), ec)) return false;
  }
  return true;
}

// What plays, in the manifest's header: --resume and merge-manifests refuse another
// choice like another camera. Several animations together are index "all", name null.
json animation_json(const AnimatedScene& motion) {
  const Animation* a = motion.animation();
  const json id = motion.animation_id();
  return {{"index", id},
          {"name", id.is_string() ? json(nullptr) : json(a->name)},
          {"duration", a->duration},
          {"channels", a->channels.size()}};
}

// Each moving node's world matrix at the frame's time: 16 numbers, column-major (as glTF's
// "matrix"), written so that they read back to the same doubles.
json node_matrices_json(const std::vector<AnimatedScene::NodeMatrix>& nodes) {
  json out = json::array();
  for (const auto& n : nodes) {
    json m = json::array();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m.push_back(n.world[c][r]);
    out.push_back({{"node", n.node}, {"name", n.name}, {"world", m}});
  }
  return out;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

void add_totals(RunTotals& sum, const RunTotals& t) {
  sum.frames += t.frames;
  sum.rays += t.rays;
  sum.wall_s += t.wall_s;
  sum.cast_s += t.cast_s;
  sum.npy_s += t.npy_s;
  sum.png_s += t.png_s;
  sum.wait_s += t.wait_s;
}

// The frames of the selection that --resume leaves to render, `manifest` keeping the
// entries of an earlier run whose files are intact (also of frames outside the selection);
// `skipped` counts the selected frames already complete. Without --resume, all of them.
std::vector<std::uint64_t> frames_to_render(
    const FramesOptions& opts, const fs::path& dir, const std::string& manifest_path,
    const json& header, FramesManifest& manifest, const std::vector<std::uint64_t>& selected,
    std::span<const std::size_t> shape, std::span<const ImageKind> kinds, std::uint64_t& skipped) {
  if (!opts.resume) return selected;
  std::vector<std::uint64_t> todo;
  remove_stale_temporaries(dir);
  std::error_code ec;
  if (fs::exists(manifest_path, ec)) {
    FramesManifest earlier = FramesManifest::read(manifest_path);
    if (std::string why = header_mismatch(header, earlier.header()); !why.empty())
      throw InputError("--resume: " + manifest_path + " is from another animation: " + why);
    for (const auto& [k, entry] : earlier.frames())
      if (frame_is_complete(dir, entry, shape, {})) manifest.set_frame(entry);
  }
  for (const std::uint64_t k : selected) {
    const json* entry = manifest.frame(k);
    if (entry && frame_is_complete(dir, *entry, shape, kinds)) {
      ++skipped;
    } else {
      todo.push_back(k);
    }
  }
  return todo;
}

// Renders the frames `todo`, `caster` the one it made (for the run's device and scene
// statistics). A static scene is cast by one caster for every frame; a moving one at each
// frame's own time (docs/conventions.md, "Animated glTF"): on the device its meshes once
// and their instances moved (a two-level BVH), else the triangles flattened at tau.
RunTotals render_frames(const FramesOptions& opts, const Scene& scene, const FramesConfig& config,
                        std::span<const std::uint64_t> todo,
                        const std::function<void(const RenderedFrame&)>& on_frame,
                        const std::function<bool()>& stop, std::unique_ptr<Caster>& caster) {
  RunTotals totals;
  if (!scene.moves()) {
    caster = start_scene_caster(opts.scene, scene, 0.0, scene.mesh);
    FrameRenderer renderer(*caster, scene.mesh, scene.camera, opts.fps, config);
    return renderer.render(todo, on_frame, stop);
  }
  for (const std::uint64_t k : todo) {
    if (stop()) break;
    const double tau = frame_time(k, opts.fps);
    const Mesh mesh = scene.mesh_at(tau);
    if (!caster) {
      caster = start_scene_caster(opts.scene, scene, tau, mesh);
    } else {
      move_scene_to(*caster, scene, tau, mesh);
    }
    FrameRenderer renderer(*caster, mesh, scene.camera, opts.fps, config);
    add_totals(totals, renderer.render(std::span(&k, 1), on_frame, stop));
  }
  if (!caster) caster = start_caster(opts.scene, scene.mesh);  // for the run's device
  return totals;
}

// The manifest's "run": counts, times and the device.
json run_json(const RunTotals& totals, std::uint64_t skipped, const Caster& caster,
              std::uint64_t tile_pixels) {
  json run = {{"frames_rendered", totals.frames},
              {"frames_skipped", skipped},
              {"rays", totals.rays},
              {"wall_ms", round_ms(totals.wall_s * 1000)},
              {"cast_ms", round_ms(totals.cast_s * 1000)},
              {"npy_ms", round_ms(totals.npy_s * 1000)},
              {"png_ms", round_ms(totals.png_s * 1000)},
              {"wait_ms", round_ms(totals.wait_s * 1000)},
              {"device", caster.describe()},
              {"tile_pixels", tile_pixels}};
  if (const auto stats = caster.scene_stats()) {
    // What the device held for the (last frame's) scene.
    run["device_bytes"] = stats->device_bytes;
    run["instances"] = stats->instances;
  }
  return run;
}

// The two summary lines on stderr: frames, rays and rates; device and host times.
void print_summary(const RunTotals& totals, std::uint64_t skipped, const CameraSpec& camera,
                   const Caster& caster) {
  const double mrays = totals.wall_s > 0 ? double(totals.rays) / totals.wall_s / 1e6 : 0.0;
  const double fps = totals.wall_s > 0 ? double(totals.frames) / totals.wall_s : 0.0;
  std::cerr << "vkpick: " << totals.frames << " frames of " << camera.width << "x" << camera.height
            << (skipped ? " (" + std::to_string(skipped) + " already done)" : std::string()) << ", "
            << totals.rays << " rays in " << format_duration(totals.wall_s) << ": "
            << fixed(mrays, 2) << " Mrays/s, " << fixed(fps, 2) << " frames/s on "
            << caster.describe() << "\n"
            << "vkpick: device " << fixed(totals.cast_s, 2) << " s; host "
            << fixed(totals.npy_s + totals.png_s, 2) << " s (npy " << fixed(totals.npy_s, 2)
            << " s, png " << fixed(totals.png_s, 2) << " s), overlapped with the device but for "
            << fixed(totals.wait_s, 2) << " s\n";
}

void run_frames(const FramesOptions& opts) {
  Scene scene = load_scene(opts.scene);
  scene.camera = scene.frames_camera(scene.camera);
  const CameraSpec& camera = scene.camera;
  const std::uint64_t count = animation_frame_count(camera, opts.fps);
  const FrameRange range =
      opts.frames.empty() ? FrameRange{0, count} : parse_frame_range(opts.frames, count);
  const Shard shard = parse_shard(opts.shard);
  const std::vector<ImageKind> kinds = parse_image_kinds(opts.images);
  if (opts.tile_pixels == 0) throw InputError("--tile-pixels must be at least 1");
  if (opts.layers == 0 || opts.layers > gpu::QUERY_MAX_SLOTS)
    throw InputError("--layers is " + std::to_string(opts.layers) + "; give a count of 1 to " +
                     std::to_string(gpu::QUERY_MAX_SLOTS));
  const auto layers = static_cast<std::uint32_t>(opts.layers);
  const std::vector<std::uint64_t> selected = select_frames(range, shard);
  // Every frame's camera is checked before anything is written: a degenerate frame
  // (eye on the look-at point, up along the view) is bad input, not a failure halfway.
  for (const std::uint64_t k : selected) validate(FrameRequest{frame_time(k, opts.fps)}, camera);

  const fs::path dir(opts.out);
  prepare_out_dir(dir, opts.resume);
  const std::string manifest_path = (dir / "frames.json").string();
  const std::vector<std::size_t> shape = frame_npy_shape(camera, layers);

  json header = manifest_header(opts.scene.mesh, scene.mesh, camera, opts.fps, layers);
  if (scene.motion) header["animation"] = animation_json(*scene.motion);
  header["selection"] = {{"frames", json::array({range.begin, range.end})},
                         {"shard", json::array({shard.index, shard.count})}};
  FramesManifest manifest(header);
  std::uint64_t skipped = 0;
  const std::vector<std::uint64_t> todo =
      frames_to_render(opts, dir, manifest_path, header, manifest, selected, shape, kinds, skipped);
  try {
    manifest.write(manifest_path);
  } catch (const RuntimeFailure& e) {
    throw InputError(std::string("--out ") + opts.out + " is not writable: " + e.what());
  }

  Progress progress(Progress::mode_for_stderr(opts.quiet), todo.size());
  auto last_manifest = std::chrono::steady_clock::now();
  StopSignals signals;
  const FramesConfig config{dir, kinds, opts.tile_pixels, layers};
  const auto on_frame = [&](const RenderedFrame& f) {
    json entry = frame_entry(f.k, f.frame, f.hits, f.files, f.timing);
    if (scene.motion)
      entry["nodes"] = node_matrices_json(scene.motion->moving_matrices(f.frame.tau));
    manifest.set_frame(std::move(entry));
    const auto now = std::chrono::steady_clock::now();
    if (manifest.frames().size() <= kManifestEveryFrameUpTo ||
        std::chrono::duration<double>(now - last_manifest).count() >= kManifestMinInterval_s) {
      manifest.write(manifest_path);
      last_manifest = now;
    }
    progress.frame_done(f.k);
  };
  const auto stop = [&] { return signals.requested(); };
  std::unique_ptr<Caster> caster;
  const RunTotals totals = render_frames(opts, scene, config, todo, on_frame, stop, caster);
  progress.finish();
  manifest.set_run(run_json(totals, skipped, *caster, opts.tile_pixels));
  manifest.write(manifest_path);
  check_validation(*caster);

  if (!opts.quiet) print_summary(totals, skipped, camera, *caster);
  if (signals.requested()) {
    throw RuntimeFailure(std::string("interrupted by ") + signal_name(signals.signal()) + ": " +
                         std::to_string(skipped + totals.frames) + " of " +
                         std::to_string(selected.size()) + " frames are in " + opts.out +
                         "; run again with --resume to finish");
  }
}

}  // namespace

void add_frames_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<FramesOptions>();
  CLI::App* cmd = add_scene_command(
      app, "frames",
      "Nearest hit under every pixel of every frame: NPY files, frames.json, PNG pictures",
      opts->scene);
  cmd->add_option("--fps", opts->fps,
                  "Frames per second (default " + std::to_string(kDefaultFps) +
                      "): frame k is at tau = k / fps, "
                      "k = 0 .. floor(duration * fps), the duration the camera's or, for a static "
                      "camera, the --animation's; a static camera of a static scene has one frame");
  cmd->add_option("--out", opts->out, "Output folder (created; must be empty unless --resume)")
      ->required();
  cmd->add_option("--frames", opts->frames, "Only frames A .. B-1 (A:B; A or B may be left out)");
  cmd->add_option("--shard", opts->shard, "Only frames k with k mod N == K (K/N, 0 <= K < N)");
  std::vector<std::string> kinds;
  for (const ImageKind kind : kImageKinds) kinds.push_back(image_kind_name(kind));
  kinds.push_back("all");
  add_choice_list_option(*cmd, "--images", opts->images, kinds,
                         "PNG pictures per frame, "
                         "a comma-separated list of kinds (all: every kind)");
  cmd->add_option("--layers", opts->layers,
                  "The first K hits of each pixel (by t, then triangle): frame_*.npy of shape "
                  "(h, w, K), layer 0 the nearest hit; 1 (default): (h, w)")
      ->type_name("K");
  cmd->add_flag("--resume", opts->resume,
                "Keep the frames already complete in --out and render the rest");
  cmd->add_flag("--quiet", opts->quiet, "No progress and no summary on stderr");
  cmd->add_option(
         "--tile-pixels", opts->tile_pixels,
         "Hits per device call (rays times --layers), rounded to whole rows (default 1048576)")
      ->group("Advanced");
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_frames(*opts); }); });
}

}  // namespace vkpick::cli
