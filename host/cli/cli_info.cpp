// `vkpick info`: what vkpick reads from a mesh: counts, objects, bounds, zero-area
// triangles, the content hash and the camera used without --camera (a builtin scene's
// own, else the mesh's default camera, camera.h), without touching the device
// (requests/mesh_info.h).
#include <iostream>
#include <memory>
#include <optional>

#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "load/builtin_scenes.h"
#include "load/open_scene.h"
#include "requests/mesh_info.h"
#include "requests/requests.h"
#include "scene/camera.h"
#include "scene/mesh.h"

namespace vkpick::cli {

namespace {

// json and text as the other commands; camera: only the camera, as a camera file.
enum class InfoFormat { json, text, camera };
inline constexpr std::pair<const char*, InfoFormat> kInfoFormats[] = {
    {"json", InfoFormat::json}, {"text", InfoFormat::text}, {"camera", InfoFormat::camera}};

struct InfoOptions {
  std::string mesh;
  std::string animation;
  std::string origin = "auto";
  InfoFormat format = InfoFormat::json;
};

// A scene graph's animations and cameras (a glTF file, builtin:orbit): what --animation
// and --camera gltf choose from.
nlohmann::json graph_json(const SceneGraph& graph, const SceneSetup& setup) {
  nlohmann::json j = nlohmann::json::object();
  nlohmann::json animations = nlohmann::json::array();
  for (std::size_t i = 0; i < graph.animations.size(); ++i) {
    const Animation& a = graph.animations[i];
    animations.push_back({{"index", i},
                          {"name", a.name},
                          {"duration", a.duration},
                          {"channels", a.channels.size()}});
  }
  nlohmann::json cameras = nlohmann::json::array();
  for (const SceneVisit& v : graph.visits) {
    const SceneNode& n = graph.nodes[v.node];
    if (n.camera < 0) continue;
    const SceneCamera& c = graph.cameras[static_cast<std::size_t>(n.camera)];
    nlohmann::json cam = {{"node", v.node},
                          {"node_name", n.name},
                          {"camera", n.camera},
                          {"name", c.name},
                          {"type", c.type}};
    if (c.type == "perspective") {
      cam["yfov"] = c.yfov;
      cam["znear"] = c.znear;
      cam["zfar"] = c.zfar ? nlohmann::json(*c.zfar) : nlohmann::json(nullptr);
    }
    cameras.push_back(cam);
  }
  if (!animations.empty()) {
    j["animations"] = animations;
    j["animation"] = setup.motion ? setup.motion->animation_id() : nlohmann::json(nullptr);
  }
  if (!cameras.empty()) j["cameras"] = cameras;
  return j;
}

void run_info(const InfoOptions& opts) {
  // The camera as open_scene chooses it without a file. A mesh too large for a default
  // camera in float is still described (its camera null, the reason in the text format);
  // --format camera fails on it.
  if (opts.format == InfoFormat::camera) {
    const SceneSetup scene =
        open_scene(opts.mesh, "", opts.animation, std::nullopt, parse_origin(opts.origin));
    print_animation_note(scene);
    std::cout << camera_to_json(scene.camera).dump() << "\n";
    return;
  }
  // The mesh is the scene at time 0 of the chosen animation (the rest pose with none).
  SceneSetup setup = open_mesh(opts.mesh, opts.animation, parse_origin(opts.origin));
  print_animation_note(setup);
  std::optional<CameraSpec> builtin_camera;
  if (setup.camera_origin == SceneSetup::CameraOrigin::builtin) builtin_camera = setup.camera;
  const Mesh& mesh = setup.mesh;
  const InfoCamera camera = info_camera(mesh, builtin_camera);
  const nlohmann::json graph =
      setup.graph ? graph_json(*setup.graph, setup) : nlohmann::json::object();
  if (opts.format == InfoFormat::text) {
    std::cout << mesh_info_text(mesh, camera);
    if (graph.contains("animations"))
      for (const auto& a : graph["animations"])
        std::cout << "animation " << a["index"].dump() << " " << a["name"].dump() << ": "
                  << a["duration"].dump() << " s, " << a["channels"].dump() << " channels"
                  << (graph["animation"] == a["index"] || graph["animation"] == "all" ? " (chosen)"
                                                                                      : "")
                  << "\n";
    if (graph.contains("cameras"))
      for (const auto& c : graph["cameras"])
        std::cout << "camera " << c["name"].dump() << " (" << c["type"].get<std::string>()
                  << ") at node " << c["node"].dump() << " " << c["node_name"].dump() << "\n";
    return;
  }
  nlohmann::json j = mesh_info_json(mesh, camera);
  for (const auto& [k, v] : graph.items()) j[k] = v;
  std::cout << j.dump() << "\n";
}

}  // namespace

void add_info_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "What vkpick reads from a mesh: triangles, vertices, objects, bounds, "
      "zero-area (degenerate) triangles, the content hash and the default camera "
      "(the one pick, frames and serve use without --camera); of a glTF file also "
      "its animations (index, name, duration, channels; the mesh is the scene at "
      "time 0) and cameras");
  cmd->add_option("--mesh", opts->mesh, "Mesh file (.obj, .ply, .stl, .gltf, .glb) or builtin:NAME")
      ->required();
  add_animation_option(*cmd, opts->animation);
  add_origin_option(*cmd, opts->origin);
  add_enum_option(*cmd, "--format", opts->format, kInfoFormats,
                  "json (default), text, or camera: only the default camera, as a camera file "
                  "for --camera (vkpick info --mesh M --format camera > cam.json)");
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_info(*opts); }); });
}

}  // namespace vkpick::cli
