// `vkpick info`: what vkpick reads from a mesh: counts, objects, bounds, zero-area
// triangles, the content hash and the camera used without --camera (a builtin scene's
// own, else the mesh's default camera, camera.h), without touching the device
// (core/mesh_info.h).
#include <iostream>
#include <memory>
#include <optional>

#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "core/builtin_scenes.h"
#include "core/camera.h"
#include "core/mesh.h"
#include "core/mesh_info.h"
#include "core/requests.h"

namespace vkpick::cli {

namespace {

// json and text as the other commands; camera: only the camera, as a camera file.
enum class InfoFormat { json, text, camera };
inline constexpr std::pair<const char*, InfoFormat> kInfoFormats[] = {
    {"json", InfoFormat::json}, {"text", InfoFormat::text}, {"camera", InfoFormat::camera}};

struct InfoOptions {
  std::string mesh;
  InfoFormat format = InfoFormat::json;
};

void run_info(const InfoOptions& opts) {
  // The camera as open_scene chooses it without a file. A mesh too large for a default
  // camera in float is still described (its camera null, the reason in the text format);
  // --format camera fails on it.
  if (opts.format == InfoFormat::camera) {
    std::cout << camera_to_json(open_scene(opts.mesh, "").camera).dump() << "\n";
    return;
  }
  std::optional<CameraSpec> builtin_camera;
  Mesh mesh;
  if (is_builtin_spec(opts.mesh)) {
    BuiltinScene scene = make_builtin(opts.mesh);
    mesh = std::move(scene.mesh);
    builtin_camera = std::move(scene.camera);
  } else {
    mesh = load_mesh(opts.mesh);
  }
  const InfoCamera camera = info_camera(mesh, builtin_camera);
  if (opts.format == InfoFormat::text) {
    std::cout << mesh_info_text(mesh, camera);
    return;
  }
  std::cout << mesh_info_json(mesh, camera).dump() << "\n";
}

}  // namespace

void add_info_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "info", "What vkpick reads from a mesh: triangles, vertices, objects, bounds, "
              "zero-area (degenerate) triangles, the content hash and the default camera "
              "(the one pick, frames and serve use without --camera)");
  cmd->add_option("--mesh", opts->mesh, "Mesh file (.obj, .ply, .stl, .gltf, .glb) or builtin:NAME")
      ->required();
  add_enum_option(*cmd, "--format", opts->format, kInfoFormats,
                  "json (default), text, or camera: only the default camera, as a camera file "
                  "for --camera (vkpick info --mesh M --format camera > cam.json)");
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_info(*opts); }); });
}

}  // namespace vkpick::cli
