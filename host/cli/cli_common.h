// What every vkpick command shares: the scene options, loading, and the mapping of
// failures to exit codes (0 ok, 2 bad input, 1 runtime failure).
#ifndef VKPICK_HOST_CLI_COMMON_H
#define VKPICK_HOST_CLI_COMMON_H

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>

#include "core/camera.h"
#include "core/caster.h"
#include "core/mesh.h"

namespace vkpick::cli {

constexpr int kExitOk = 0;
constexpr int kExitRuntime = 1;
constexpr int kExitInput = 2;

struct SceneOptions {
  std::string mesh;     // FILE or builtin:NAME
  std::string camera;   // CAM.json; optional for builtin scenes (their default camera)
  std::string backend = "vulkan";
  std::string accel = "bvh";  // --accel bvh|brute: the Vulkan backend's search
  std::string device;   // --device INDEX|NAME (else VKPICK_DEVICE)
};

void add_scene_options(CLI::App& cmd, SceneOptions& opts, bool camera_required);
void add_device_option(CLI::App& cmd, std::string& device);

struct Scene {
  Mesh mesh;
  CameraSpec camera;
};
// Loads the mesh and the camera (the builtin scene's default camera when none is given).
Scene load_scene(const SceneOptions& opts);

// Starts the chosen backend with the scene's triangles uploaded.
std::unique_ptr<Caster> start_caster(const SceneOptions& opts, const Mesh& mesh);

// Runs a command body, printing any failure as one line on stderr and returning the
// exit code. With VKPICK_VALIDATION set, validation messages seen by the caster fail it.
int run_command(const std::function<void()>& body);

// Called before the caster goes away: fails the command if validation reported anything.
void check_validation(const Caster& caster);

}  // namespace vkpick::cli

#endif  // VKPICK_HOST_CLI_COMMON_H
