#include "cli/cli_common.h"

#include <cstdio>
#include <exception>
#include <iostream>

#include "core/builtin_scenes.h"
#include "core/errors.h"

namespace vkpick::cli {

void add_device_option(CLI::App& cmd, std::string& device) {
  cmd.add_option("--device", device,
                 "Vulkan device by index or name substring (default: VKPICK_DEVICE, else "
                 "discrete > integrated > virtual > cpu)");
}

void add_scene_options(CLI::App& cmd, SceneOptions& opts, bool camera_required) {
  cmd.add_option("--mesh", opts.mesh,
                 "Mesh file (.obj, .ply, .stl, .gltf, .glb) or builtin:NAME (" +
                 [] {
                   std::string names;
                   for (const auto& n : builtin_names()) names += (names.empty() ? "" : ", ") + n;
                   return names;
                 }() + ")")
      ->required();
  auto* cam = cmd.add_option("--camera", opts.camera,
                             "Camera file (JSON; see docs/conventions.md); builtin scenes "
                             "have a default camera");
  if (camera_required) cam->required();
  add_backend_options(cmd, opts,
                      "bvh (default) or brute: how the Vulkan backend finds the nearest triangle; "
                      "both give the same answer (brute force is the oracle)");
  add_device_option(cmd, opts.device);
}

void add_backend_options(CLI::App& cmd, SceneOptions& opts, const std::string& accel_help) {
  add_enum_option(cmd, "--backend", opts.backend, kBackendNames,
                  "vulkan (default) or cpu (the reference caster)");
  add_enum_option(cmd, "--accel", opts.accel, kAccelNames, accel_help);
}

Scene load_scene(const SceneOptions& opts) {
  Scene scene;
  if (is_builtin_spec(opts.mesh)) {
    BuiltinScene builtin = make_builtin(opts.mesh);
    scene.mesh = std::move(builtin.mesh);
    scene.camera = opts.camera.empty() ? builtin.camera : load_camera_file(opts.camera);
  } else {
    if (opts.camera.empty())
      throw InputError("--camera is required for a mesh file (only builtin scenes have a default camera)");
    scene.mesh = load_mesh(opts.mesh);
    scene.camera = load_camera_file(opts.camera);
  }
  return scene;
}

std::unique_ptr<Caster> start_caster(const SceneOptions& opts, const Mesh& mesh) {
  return make_caster(opts.backend, device_choice_from(opts.device), to_gpu_triangles(mesh),
                     opts.accel);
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
      case VKP_TOO_LARGE:
        return kExitInput;
      default:
        return kExitRuntime;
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
