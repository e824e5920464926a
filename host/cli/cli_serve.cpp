// `vkpick serve`: loads the scene once, keeps it on the device and answers pick, cast,
// camera, frame, info, health and shutdown requests over stdio (JSON Lines, the default)
// or HTTP on loopback (--listen). Protocol, limits and security: docs/service.md.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "base/errors.h"
#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "load/open_scene.h"
#include "service/fault_injection.h"
#include "service/transport/http_transport.h"
#include "service/service.h"
#include "service/shutdown.h"
#include "service/transport/stdio_transport.h"

namespace vkpick::cli {

namespace {

struct ServeOptions {
  SceneOptions scene;
  std::string listen;
  bool allow_remote = false;
  std::string token, token_file;
  std::string out_root;
  std::string scene_root;
  service::Limits limits;
  long long request_timeout_ms = 30000;
  long long batch_window_us = 1000;
  long long recovery_backoff_ms = 100;
  long long read_deadline_ms = 10000;
};

constexpr std::size_t kMinTokenLength = 16;

std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read --token-file " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string t = ss.str();
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r' || t.back() == ' ')) t.pop_back();
  return t;
}

// Checks the options and fills in the limits they give; returns the HTTP transport's
// options. Runs before the slow device start-up: a typo in a folder name fails at once.
service::HttpOptions check_serve_options(ServeOptions& opts) {
  std::string token = opts.token;
  if (!opts.token_file.empty()) {
    if (!token.empty()) throw InputError("give --token or --token-file, not both");
    token = read_token_file(opts.token_file);
  }
  service::HttpOptions http;
  if (!opts.listen.empty()) {
    http.listen = service::parse_listen(opts.listen);
    if (!http.listen.loopback && !opts.allow_remote)
      throw InputError("--listen " + opts.listen +
                       " is not a loopback address; binding it needs --allow-remote (and --token)");
    if (!http.listen.loopback && token.empty())
      throw InputError(
          "--allow-remote needs --token or --token-file: a service reachable from other machines "
          "must check a token");
  } else if (opts.allow_remote || !token.empty()) {
    throw InputError("--allow-remote, --token and --token-file apply to --listen (HTTP)");
  }
  if (!token.empty() && token.size() < kMinTokenLength)
    throw InputError("the token must have at least " + std::to_string(kMinTokenLength) +
                     " characters");
  http.token = token;
  if (opts.limits.max_connections < 1 || opts.limits.max_connections > 1024)
    throw InputError("--max-connections must be in 1..1024");
  if (opts.limits.max_rays < 1 || opts.limits.max_pending < 1 || opts.limits.max_request_bytes < 64)
    throw InputError(
        "--max-rays and --max-pending must be at least 1, --max-request-bytes at least 64");
  if (opts.request_timeout_ms < 1 || opts.batch_window_us < 0)
    throw InputError("--request-timeout-ms must be positive and --batch-window-us not negative");
  opts.limits.request_timeout = std::chrono::milliseconds(opts.request_timeout_ms);
  if (opts.read_deadline_ms < 1) throw InputError("--read-deadline-ms must be positive");
  http.read_deadline = std::chrono::milliseconds(opts.read_deadline_ms);
  opts.limits.batch_window = std::chrono::microseconds(opts.batch_window_us);
  opts.limits.max_batch_rays = std::max(opts.limits.max_batch_rays, opts.limits.max_rays);

  if (!opts.out_root.empty() && !std::filesystem::is_directory(opts.out_root))
    throw InputError("--out-root " + opts.out_root + " is not an existing folder");
  if (opts.limits.recovery_attempts < 1 || opts.recovery_backoff_ms < 1)
    throw InputError("--recovery-attempts and --recovery-backoff-ms must be at least 1");
  opts.limits.recovery_backoff = std::chrono::milliseconds(opts.recovery_backoff_ms);
  if (!opts.scene_root.empty() && !std::filesystem::is_directory(opts.scene_root))
    throw InputError("--scene-root " + opts.scene_root + " is not an existing folder");
  return http;
}

// How the service makes a caster for each scene it serves (with the device faults that
// VKPICK_FAULT asks for, announced on stderr).
service::SceneFactory scene_factory(const ServeOptions& opts) {
  const char* fault = std::getenv("VKPICK_FAULT");
  auto faults = service::parse_faults(fault ? fault : "");
  if (faults) std::cerr << "vkpick serve: VKPICK_FAULT=" << fault << ": injecting device faults\n";
  // The host keeps each scene: a device made again after a loss gets it from here, nothing
  // is read from disk again. On the Vulkan BVH backend the host keeps the BVH of a static
  // scene itself, built here once per scene: every device, the first and each one made
  // again, only uploads it. A moving scene is made at time 0 as the CLI makes it (its
  // meshes as instances on the Vulkan BVH backend) and moved to each request's time.
  service::SceneFactory make =
      [backend = opts.scene.backend, device = device_choice_from(opts.scene.device),
       accel = opts.scene.accel,
       faults](std::shared_ptr<const SceneSetup> setup) -> service::CasterFactory {
    if (setup->moves()) {
      return [backend, device, accel, setup, faults] {
        return service::with_faults(
            make_scene_caster(backend, device, accel, *setup, 0.0, setup->mesh), faults);
      };
    }
    auto triangles =
        std::make_shared<const std::vector<gpu::Triangle>>(to_gpu_triangles(setup->mesh));
    if (backend == Backend::vulkan && accel == Accel::bvh) {
      auto bvh = std::make_shared<const HostBvh>(*triangles);
      return [device, bvh, faults] {
        return service::with_faults(make_caster_from_bvh(device, bvh), faults);
      };
    }
    return [backend, device, accel, triangles, faults] {
      return service::with_faults(make_caster(backend, device, *triangles, accel), faults);
    };
  };
  return make;
}

service::ServiceOptions service_options(const ServeOptions& opts, service::Shutdown& shutdown) {
  service::ServiceOptions so;
  so.limits = opts.limits;
  so.out_root = opts.out_root;
  so.scene_root = opts.scene_root;
  so.animation = opts.scene.animation;
  so.backend = opts.scene.backend;
  so.accel = opts.scene.accel;
  so.on_shutdown = [&shutdown] { shutdown.request("shutdown request"); };
  so.on_device_gone = [&shutdown] {
    shutdown.request("the device was lost and could not be made again");
  };
  return so;
}

// SIGHUP: the mesh (and camera) files the service was started with, read again.
void reload_on_hangup(service::SignalWatcher& signals, service::Service& svc,
                      const SceneOptions& scene) {
  signals.on_hangup([&svc, mesh = scene.mesh, camera = scene.camera, animation = scene.animation] {
    std::cerr << "vkpick serve: SIGHUP: reloading " << mesh
              << (camera.empty() ? "" : " and " + camera) << "\n";
    try {
      SceneSetup setup = open_scene(mesh, camera, animation);
      std::optional<CameraSpec> cam;
      if (!camera.empty()) cam = setup.camera;
      svc.reload(std::move(setup), std::move(cam));
    } catch (const std::exception& e) {
      std::cerr << "vkpick serve: scene reload failed, the old scene serves on: " << e.what()
                << std::endl;
    }
  });
}

// The exit status: kExitOk, or kExitDeviceGone after a lost device that could not be made
// again; other failures throw.
int run_serve(ServeOptions& opts) {
  // Before any thread starts, so that every thread inherits the blocked signals.
  service::Shutdown shutdown;
  service::SignalWatcher signals(shutdown);

  const service::HttpOptions http = check_serve_options(opts);
  Scene scene = load_scene(opts.scene);
  service::SceneFactory make = scene_factory(opts);
  const service::ServiceOptions so = service_options(opts, shutdown);
  const std::string source = scene.mesh.source;
  const std::size_t triangle_count = scene.mesh.triangles.size();
  CameraSpec camera = scene.camera;
  service::Service svc(std::move(scene), std::move(camera), std::move(make), so);
  std::cerr << "vkpick serve: " << source << " (" << triangle_count << " triangles) on "
            << svc.device_name() << "\n";
  // The handler goes before svc does, whichever way this function ends.
  struct HangupReset {
    service::SignalWatcher& s;
    ~HangupReset() { s.on_hangup({}); }
  } hangup_reset{signals};
  reload_on_hangup(signals, svc, opts.scene);

  if (opts.listen.empty()) {
    std::cerr << "vkpick serve: ready: JSON Lines on stdin/stdout" << std::endl;
    service::run_stdio(svc, shutdown);
  } else {
    service::run_http(svc, http, shutdown);
  }
  signals.on_hangup({});
  svc.begin_shutdown();
  svc.drain();
  if (const std::uint32_t v = svc.validation_messages(); v > 0)
    throw RuntimeFailure("Vulkan validation reported " + std::to_string(v) + " message(s)");
  if (svc.device_gone()) {
    std::cerr << "vkpick serve: stopped: the device was lost and could not be made again (exit "
              << kExitDeviceGone << ")" << std::endl;
    return kExitDeviceGone;
  }
  std::cerr << "vkpick serve: stopped" << std::endl;
  return kExitOk;
}

}  // namespace

void add_serve_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<ServeOptions>();
  opts->scene.origin = "zero";
  CLI::App* cmd = add_scene_command(app, "serve",
                                    "Keep the scene on the device and answer requests (JSON Lines "
                                    "on stdio, or HTTP with --listen)",
                                    opts->scene, false);
  cmd->footer("Protocol, limits and security: docs/service.md");
  cmd->add_option("--listen", opts->listen,
                  "Serve HTTP on HOST:PORT (loopback; port 0 picks a free one) instead of stdio");
  cmd->add_flag("--allow-remote", opts->allow_remote,
                "Allow a non-loopback --listen address (needs --token)");
  cmd->add_option("--token", opts->token,
                  "Bearer token every HTTP request must carry (at least 16 characters)");
  cmd->add_option("--token-file", opts->token_file,
                  "Read the bearer token from a file (keeps it out of ps)");
  cmd->add_option("--out-root", opts->out_root,
                  "The only folder frame requests may write into (off when not given)");
  cmd->add_option(
      "--scene-root", opts->scene_root,
      "The only folder PUT /v1/scene may load meshes and cameras from (off when not given)");
  auto& l = opts->limits;
  cmd->add_option("--max-request-bytes", l.max_request_bytes, "Bytes of one request line or body")
      ->capture_default_str();
  cmd->add_option("--max-rays", l.max_rays, "Pixels of one pick, rays of one cast")
      ->capture_default_str();
  cmd->add_option("--max-connections", l.max_connections,
                  "HTTP connections served at once (1..1024)")
      ->capture_default_str();
  cmd->add_option("--max-pending", l.max_pending, "Requests waiting for the device at once")
      ->capture_default_str();
  cmd->add_option("--request-timeout-ms", opts->request_timeout_ms,
                  "Time from receiving a request to its answer")
      ->capture_default_str();
  cmd->add_option(
         "--read-deadline-ms", opts->read_deadline_ms,
         "HTTP: time from a request's first byte to its last (headers and body); past it 408")
      ->capture_default_str();
  cmd->add_option(
         "--batch-window-us", opts->batch_window_us,
         "Longest wait of a batch for company while requests arrive together (0: never wait)")
      ->capture_default_str();
  cmd->add_option("--max-batch-rays", l.max_batch_rays, "Rays of several requests in one dispatch")
      ->capture_default_str();
  cmd->add_option("--recovery-attempts", l.recovery_attempts,
                  "Attempts at making a lost device again before exiting with status 3")
      ->capture_default_str();
  cmd->add_option("--recovery-backoff-ms", opts->recovery_backoff_ms,
                  "Wait before the second recovery attempt (doubling after each failure)")
      ->capture_default_str();
  cmd->callback([opts, &exit_code] {
    int status = kExitOk;
    exit_code = run_command([&] { status = run_serve(*opts); });
    if (exit_code == kExitOk) exit_code = status;
  });
}

}  // namespace vkpick::cli
