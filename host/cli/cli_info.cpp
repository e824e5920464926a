// `vkpick info`: what vkpick reads from a mesh: counts, objects, bounds, zero-area
// triangles and the content hash (core/mesh_info.h), without touching the device.
#include <iostream>
#include <memory>

#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "core/mesh.h"
#include "core/mesh_info.h"

namespace vkpick::cli {

namespace {

struct InfoOptions {
  std::string mesh;
  OutputFormat format = OutputFormat::json;
};

void run_info(const InfoOptions& opts) {
  const Mesh mesh = load_mesh(opts.mesh);
  if (opts.format == OutputFormat::text) {
    std::cout << mesh_info_text(mesh);
    return;
  }
  std::cout << mesh_info_json(mesh).dump() << "\n";
}

}  // namespace

void add_info_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "info", "What vkpick reads from a mesh: triangles, vertices, objects, bounds, "
              "zero-area (degenerate) triangles and the content hash");
  cmd->add_option("--mesh", opts->mesh, "Mesh file (.obj, .ply, .stl, .gltf, .glb) or builtin:NAME")
      ->required();
  add_enum_option(*cmd, "--format", opts->format, kOutputFormats, "json (default) or text");
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_info(*opts); }); });
}

}  // namespace vkpick::cli
