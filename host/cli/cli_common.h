// What every vkpick command shares: the scene options, loading, and the mapping of
// failures to exit codes (0 ok, 2 bad input, 1 runtime failure).
#ifndef VKPICK_HOST_CLI_COMMON_H
#define VKPICK_HOST_CLI_COMMON_H

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "cast/caster.h"
#include "cast/scene_caster.h"
#include "requests/requests.h"
#include "scene/camera.h"
#include "scene/mesh.h"
#include "scene/scene_setup.h"

namespace vkpick::cli {

constexpr int kExitOk = 0;
constexpr int kExitRuntime = 1;
constexpr int kExitInput = 2;
// vkpick serve: the device was lost and every attempt at making it again failed; a
// supervisor should start the service again (docs/service.md, "Recovery").
constexpr int kExitDeviceGone = 3;

// --format of the commands that print: JSON (one object per line) or text for people.
enum class OutputFormat { json, text };
inline constexpr std::pair<const char*, OutputFormat> kOutputFormats[] = {
    {"json", OutputFormat::json}, {"text", OutputFormat::text}};

struct SceneOptions {
  std::string mesh;    // FILE or builtin:NAME
  std::string camera;  // CAM.json; optional (a builtin scene's camera, else the mesh's default)
  Backend backend = Backend::vulkan;
  Accel accel = Accel::bvh;     // --accel bvh|brute: the Vulkan backend's search
  std::string device;           // --device INDEX|NAME (else VKPICK_DEVICE)
  std::string animation;        // --animation INDEX|NAME|all|none ("": choose_animation's default)
  std::string size;             // --size WxH (--camera gltf only)
  std::string origin = "auto";  // --origin auto|zero|X,Y,Z (parse_origin, scene/mesh.h)
};

// The subcommand `name` of a command that casts against a scene (pick, frames, select,
// serve), with the scene's options into `opts`: --mesh, --camera, --size, --animation,
// --origin, --backend, --accel, --device. with_origin false leaves --origin out (vkpick
// serve, whose requests are in the file's coordinates as floats: its scene origin is
// (0, 0, 0)).
CLI::App* add_scene_command(CLI::App& app, const std::string& name, const std::string& about,
                            SceneOptions& opts, bool with_origin = true);
// --origin auto|zero|X,Y,Z (add_scene_command adds it; cast and info add it alone).
void add_origin_option(CLI::App& cmd, std::string& origin);
void add_device_option(CLI::App& cmd, std::string& device);
// --time TAU: the one time a command casts at (pick, select).
void add_time_option(CLI::App& cmd, double& time);
// --animation INDEX|NAME|all|none (add_scene_command adds it; cast and info add it alone).
void add_animation_option(CLI::App& cmd, std::string& animation);
// --backend and --accel (every command that casts against a scene has both).
void add_backend_options(CLI::App& cmd, SceneOptions& opts, const std::string& accel_help);

// An option whose value is one of `names`, stored as its enum value by a CLI11
// transformer. Any other value is a usage error (exit code 2) worded as CLI::IsMember
// words it ("--backend: cuda not in {vulkan,cpu}"); unlike CLI::CheckedTransformer, the
// values' numbers ("--backend 1") are refused too. Help shows TEXT:{name,...}.
template <class E, std::size_t N>
CLI::Option* add_enum_option(CLI::App& cmd, const std::string& flag, E& target,
                             const std::pair<const char*, E> (&names)[N], const std::string& help) {
  std::string set = "{";
  for (std::size_t i = 0; i < N; ++i) set += std::string(i ? "," : "") + names[i].first;
  set += "}";
  CLI::Validator to_enum(
      [&names, set](std::string& input) -> std::string {
        for (const auto& [name, value] : names) {
          if (input == name) {
            input = std::to_string(static_cast<int>(value));
            return {};
          }
        }
        return input + " not in " + set;
      },
      set);
  return cmd.add_option(flag, target, help)->transform(to_enum)->type_name("TEXT");
}

// --hits K|all, --max-hits N and --query nearest|any (pick and cast): what each ray answers
// (docs/conventions.md, "Queries"). Kept as text so that a bad value is named as given.
enum class QueryKind { nearest, any };
inline constexpr std::pair<const char*, QueryKind> kQueryKinds[] = {{"nearest", QueryKind::nearest},
                                                                    {"any", QueryKind::any}};
struct QueryOptions {
  std::optional<std::string> hits;
  std::optional<std::string> max_hits;  // not given: kDefaultMaxHits
  QueryKind query = QueryKind::nearest;
};
void add_query_options(CLI::App& cmd, QueryOptions& opts);
// The request's HitsSpec; InputError naming the bad option (a bad count, --hits with
// --query any, --max-hits without --hits all).
HitsSpec hits_spec(const QueryOptions& opts);

// --size WxH; InputError naming it when it is not two sides in range.
glm::uvec2 parse_size(const std::string& text);

using Scene = SceneSetup;
// Loads the mesh and the camera by open_scene (load/open_scene.h): the --camera file, else a
// builtin scene's camera, else the mesh's default camera, which one line on stderr names
// (as print_animation_note prints the default --animation's note).
Scene load_scene(const SceneOptions& opts);
// The scene's animation_note, where it has one, as one line on stderr.
void print_animation_note(const SceneSetup& scene);

// The stderr line saying a mesh file is cast with its default camera.
std::string default_camera_notice(const std::string& mesh_spec, const CameraSpec& camera);

// --camera's help text (pick, frames, serve).
extern const char* const kCameraHelp;

// Starts the chosen backend with the scene's triangles uploaded.
std::unique_ptr<Caster> start_caster(const SceneOptions& opts, const Mesh& mesh);

// make_scene_caster (cast/scene_caster.h) with the chosen backend, device and accel; the
// caster moves with move_scene_to.
std::unique_ptr<Caster> start_scene_caster(const SceneOptions& opts, const SceneSetup& scene,
                                           double tau, const Mesh& mesh);

// Runs a command body, printing any failure as one line on stderr and returning the
// exit code. With VKPICK_VALIDATION set, validation messages fail it: those the caster saw
// (check_validation) and those reported once the body returned, as its device and
// instance were destroyed.
int run_command(const std::function<void()>& body);

// Called before the caster goes away: fails the command if validation reported anything.
void check_validation(const Caster& caster);

}  // namespace vkpick::cli

#endif  // VKPICK_HOST_CLI_COMMON_H
