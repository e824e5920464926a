#include "cli/cli_common.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>

#include "base/errors.h"
#include "load/builtin_scenes.h"
#include "load/open_scene.h"
#include "requests/requests.h"

namespace vkpick::cli {

void add_device_option(CLI::App& cmd, std::string& device) {
  cmd.add_option("--device", device,
                 "Vulkan device by index or name substring (default: VKPICK_DEVICE, else "
                 "discrete > integrated > virtual > cpu)");
}

void add_time_option(CLI::App& cmd, double& time) {
  cmd.add_option("--time", time,
                 "Time tau in seconds (default 0): of the camera's animation, in [0, duration], "
                 "and of the scene's (--animation)");
}

CLI::App* add_scene_command(CLI::App& app, const std::string& name, const std::string& about,
                            SceneOptions& opts, bool with_origin) {
  CLI::App& cmd = *app.add_subcommand(name, about);
  cmd.add_option(
         "--mesh", opts.mesh,
         "Mesh file (.obj, .ply, .stl, .gltf, .glb) or builtin:NAME (" +
             [] {
               std::string names;
               for (const auto& n : builtin_names()) names += (names.empty() ? "" : ", ") + n;
               return names;
             }() +
             ")")
      ->required();
  cmd.add_option("--camera", opts.camera, kCameraHelp);
  cmd.add_option("--size", opts.size,
                 "The viewport of --camera gltf, W x H pixels (default 640x480; the aspect is "
                 "W / H)")
      ->type_name("WxH");
  add_animation_option(cmd, opts.animation);
  if (with_origin) add_origin_option(cmd, opts.origin);
  add_backend_options(cmd, opts,
                      "bvh (default) or brute: how the Vulkan backend finds the nearest triangle; "
                      "both give the same answer (brute force is the oracle)");
  add_device_option(cmd, opts.device);
  return &cmd;
}

void add_animation_option(CLI::App& cmd, std::string& animation) {
  cmd.add_option("--animation", animation,
                 "The glTF animation the scene moves by, by index or name; all for every "
                 "animation together (refused where two target the same node property); or "
                 "none for the rest pose (default: all where no two target the same node "
                 "property, else the first, said on stderr); its time is the pick or frame "
                 "time tau, in seconds (docs/conventions.md, \"Animated glTF\")")
      ->type_name("INDEX|NAME|all|none");
}

void add_origin_option(CLI::App& cmd, std::string& origin) {
  cmd.add_option("--origin", origin,
                 "The scene origin the mesh is stored about, as float offsets from it: auto "
                 "(default: the bounds' centre on a coarse power-of-two grid, (0, 0, 0) near "
                 "the origin), zero, or X,Y,Z; answers are in world coordinates either way "
                 "(docs/conventions.md, \"Scene origin\")")
      ->type_name("auto|zero|X,Y,Z");
}

void add_backend_options(CLI::App& cmd, SceneOptions& opts, const std::string& accel_help) {
  add_enum_option(cmd, "--backend", opts.backend, kBackendNames,
                  "vulkan (default) or cpu (the reference caster)");
  add_enum_option(cmd, "--accel", opts.accel, kAccelNames, accel_help);
}

void add_query_options(CLI::App& cmd, QueryOptions& opts) {
  cmd.add_option("--hits", opts.hits,
                 "K (1 to " + std::to_string(gpu::QUERY_MAX_SLOTS) +
                     "): the first K hits along each ray, by t then triangle; all: every hit, "
                     "up to --max-hits (docs/conventions.md, \"Queries\")")
      ->type_name("K|all");
  cmd.add_option("--max-hits", opts.max_hits,
                 "The cap of --hits all (default " + std::to_string(kDefaultMaxHits) +
                     ", at most " + std::to_string(gpu::QUERY_MAX_SLOTS - 1) +
                     "); a ray with more is marked truncated")
      ->type_name("N");
  add_enum_option(cmd, "--query", opts.query, kQueryKinds,
                  "nearest (default): the nearest hit; any: only whether the ray hits anything "
                  "(stops at the first hit found)");
}

HitsSpec hits_spec(const QueryOptions& opts) {
  if (opts.query == QueryKind::any) {
    if (opts.hits)
      throw InputError("--hits " + printable(*opts.hits) +
                       " and --query any exclude each other: any answers only whether a ray hits");
    if (opts.max_hits) throw InputError("--max-hits applies to --hits all, not to --query any");
    return HitsSpec::any();
  }
  std::uint32_t max_hits = kDefaultMaxHits;
  if (opts.max_hits) {
    const std::string& t = *opts.max_hits;
    const bool digits = !t.empty() && t.size() <= 9 && std::all_of(t.begin(), t.end(), [](char c) {
      return c >= '0' && c <= '9';
    });
    const unsigned long long n = digits ? std::stoull(t) : 0;
    if (!digits || n == 0 || n >= gpu::QUERY_MAX_SLOTS)
      throw InputError("--max-hits is \"" + printable(t) + "\"; give a count of 1 to " +
                       std::to_string(gpu::QUERY_MAX_SLOTS - 1));
    if (opts.hits != "all") throw InputError("--max-hits applies to --hits all only");
    max_hits = static_cast<std::uint32_t>(n);
  }
  if (!opts.hits) return HitsSpec{};
  return parse_hits(*opts.hits, max_hits, "--hits");
}

const char* const kCameraHelp =
    "Camera file (JSON; docs/conventions.md), or gltf / gltf:NAME: the glTF file's first "
    "perspective camera node (or the one named NAME), moved by --animation, with --size. Without "
    "it a builtin scene uses its own camera "
    "and a mesh file its default camera: static, looking along -z at the centre of its "
    "bounding sphere, which fills a 60 degree vertical field of view, 640x480 "
    "(`vkpick info --mesh FILE --format camera` prints it)";

std::string default_camera_notice(const std::string& mesh_spec, const CameraSpec& camera) {
  return "vkpick: no --camera: using the default camera of the mesh (" +
         describe_default_camera(camera) + "; docs/conventions.md); `vkpick info --mesh " +
         printable(mesh_spec) + " --format camera` prints it as a camera file";
}

glm::uvec2 parse_size(const std::string& text) {
  const auto x = text.find('x');
  auto number = [&](std::string_view t) -> std::uint64_t {
    if (t.empty() || t.size() > 6 ||
        !std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return 0;
    return std::stoull(std::string(t));
  };
  const std::uint64_t w = x == std::string::npos ? 0 : number(std::string_view(text).substr(0, x));
  const std::uint64_t h = x == std::string::npos ? 0 : number(std::string_view(text).substr(x + 1));
  if (w == 0 || h == 0 || w > kMaxViewportSide || h > kMaxViewportSide ||
      w * h > kMaxViewportPixels)
    throw InputError("--size is \"" + printable(text) + "\"; give WxH, each side 1 to " +
                     std::to_string(kMaxViewportSide) + " and at most 2^28 pixels in all");
  return {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h)};
}

void print_animation_note(const SceneSetup& scene) {
  if (!scene.animation_note.empty()) std::cerr << "vkpick: " << scene.animation_note << std::endl;
}

Scene load_scene(const SceneOptions& opts) {
  std::optional<glm::uvec2> size;
  if (!opts.size.empty()) size = parse_size(opts.size);
  Scene scene = open_scene(opts.mesh, opts.camera, opts.animation, size, parse_origin(opts.origin));
  print_animation_note(scene);
  if (scene.camera_origin == Scene::CameraOrigin::mesh_default)
    std::cerr << default_camera_notice(opts.mesh, scene.camera) << std::endl;
  return scene;
}

std::unique_ptr<Caster> start_caster(const SceneOptions& opts, const Mesh& mesh) {
  return make_caster(opts.backend, device_choice_from(opts.device), to_gpu_triangles(mesh),
                     opts.accel);
}

std::unique_ptr<Caster> start_scene_caster(const SceneOptions& opts, const SceneSetup& scene,
                                           double tau, const Mesh& mesh) {
  return make_scene_caster(opts.backend, device_choice_from(opts.device), opts.accel, scene, tau,
                           mesh);
}

void check_validation(const Caster& caster) {
  if (uint32_t n = caster.validation_messages(); n > 0)
    throw RuntimeFailure("Vulkan validation reported " + std::to_string(n) + " message(s)");
}

namespace {

// Every validation message of the run fails it, also those reported after the command's
// own check, while its device and instance were destroyed (the body's caster is gone once
// the body returns), and those of commands that make no caster (devices).
int check_all_validation() {
  if (const uint32_t n = validation_messages_total(); n > 0) {
    std::cerr << "vkpick: error: Vulkan validation reported " << n
              << " message(s) in this run (printed above)\n";
    return kExitRuntime;
  }
  return kExitOk;
}

}  // namespace

int run_command(const std::function<void()>& body) {
  try {
    body();
    return check_all_validation();
  } catch (const InputError& e) {
    std::cerr << "vkpick: error: " << e.what() << "\n";
    return kExitInput;
  } catch (const EngineError& e) {
    std::cerr << "vkpick: error: " << e.what() << "\n";
    switch (e.status) {
      case VKP_NO_DEVICE:
        std::cerr << "vkpick: hint: no usable Vulkan device; install Mesa's lavapipe "
                     "(scripts/setup) or run with --backend cpu\n";
        return kExitRuntime;
      case VKP_TOO_LARGE: return kExitInput;
      default: return kExitRuntime;
    }
  } catch (const std::bad_alloc&) {
    std::cerr << "vkpick: error: out of host memory\n";
    return kExitRuntime;
  } catch (const std::exception& e) {
    std::cerr << "vkpick: error: " << e.what() << "\n";
    return kExitRuntime;
  }
}

}  // namespace vkpick::cli
