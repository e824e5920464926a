// `vkpick info`: what vkpick reads from a mesh: counts, objects, bounds, zero-area
// triangles, the content hash (mesh.h) and the camera used without --camera (a builtin
// scene's own, else the mesh's default camera, camera.h), without touching the device.
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "core/builtin_scenes.h"
#include "core/camera.h"
#include "core/mesh.h"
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

struct MeshInfo {
  glm::vec3 lo{std::numeric_limits<float>::infinity()};
  glm::vec3 hi{-std::numeric_limits<float>::infinity()};
  std::size_t zero_area = 0;
  std::vector<std::size_t> object_triangles;
};

MeshInfo summarize(const Mesh& mesh) {
  MeshInfo info;
  info.object_triangles.assign(mesh.object_names.size(), 0);
  const std::vector<gpu::Triangle> tris = to_gpu_triangles(mesh);  // decides zero area once
  const Bounds bounds = mesh_bounds(mesh);
  info.lo = bounds.lo;
  info.hi = bounds.hi;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (tris[i].v0.w == 0.0f) ++info.zero_area;
    ++info.object_triangles[mesh.triangle_object[i]];
  }
  return info;
}

void run_info(const InfoOptions& opts) {
  // The camera as open_scene chooses it without a file. A mesh too large for a default
  // camera in float is still described (its camera null, the reason in the text format);
  // --format camera fails on it.
  Mesh mesh;
  nlohmann::json camera;
  std::string no_camera;
  if (is_builtin_spec(opts.mesh) || opts.format == InfoFormat::camera) {
    SceneSetup scene = open_scene(opts.mesh, "");
    mesh = std::move(scene.mesh);
    camera = camera_to_json(scene.camera);
  } else {
    mesh = load_mesh(opts.mesh);
    try {
      camera = camera_to_json(default_camera(mesh));
    } catch (const InputError& e) {
      no_camera = e.what();
    }
  }
  if (opts.format == InfoFormat::camera) {
    std::cout << camera.dump() << "\n";
    return;
  }
  const MeshInfo info = summarize(mesh);
  const std::string hash = mesh_hash(mesh);
  if (opts.format == InfoFormat::text) {
    std::ostringstream out;
    out << "mesh: " << mesh.source << "\n"
        << "triangles: " << mesh.triangles.size() << "\n"
        << "vertices: " << mesh.vertices.size() << "\n"
        << "zero-area triangles: " << info.zero_area << "\n"
        << "bounds: (" << info.lo.x << ", " << info.lo.y << ", " << info.lo.z << ") .. ("
        << info.hi.x << ", " << info.hi.y << ", " << info.hi.z << ")\n"
        << "hash: " << hash << "\n"
        << "default camera: " << (no_camera.empty() ? camera.dump() : "none (" + no_camera + ")") << "\n"
        << "objects: " << mesh.object_names.size() << "\n";
    for (std::size_t i = 0; i < mesh.object_names.size(); ++i)
      out << "  " << i << " " << mesh.object_names[i] << ": " << info.object_triangles[i]
          << " triangles\n";
    std::cout << out.str();
    return;
  }
  nlohmann::json objects = nlohmann::json::array();
  for (std::size_t i = 0; i < mesh.object_names.size(); ++i)
    objects.push_back({{"id", i}, {"name", mesh.object_names[i]},
                       {"triangles", info.object_triangles[i]}});
  const nlohmann::json j = {
      {"mesh", mesh.source},
      {"triangles", mesh.triangles.size()},
      {"vertices", mesh.vertices.size()},
      {"objects", objects},
      {"bounds", {{"min", {info.lo.x, info.lo.y, info.lo.z}}, {"max", {info.hi.x, info.hi.y, info.hi.z}}}},
      {"zero_area_triangles", info.zero_area},
      {"hash", hash},
      {"default_camera", camera},
  };
  std::cout << j.dump() << "\n";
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
