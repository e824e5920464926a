// `vkpick cast`: the nearest hit of arbitrary rays, one-shot, NPY in and out.
//   in:  (N, 6) float32 origin + direction (Open3D's ray layout), or (N, 8) with tmin, tmax
//   out: shape (N,) of the hit dtype [('t','<f4'),('prim','<i4'),('a','<f4'),('b','<f4')]
// A direction need not be unit (t is in units of its length); tmin defaults to 0 and
// tmax to +inf. NaN anywhere, an infinite origin or direction, or a zero direction is an
// error naming the ray.
#include <chrono>
#include <iostream>

#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "core/errors.h"
#include "core/executors.h"
#include "io/npy.h"

namespace vkpick::cli {

namespace {

struct CastOptions {
  SceneOptions scene;
  std::string rays, out;
  bool quiet = false;
};

CastRequest read_rays(const std::string& path) {
  const npy::FloatArray arr = npy::read_float32(path);
  if (arr.shape.size() != 2 || (arr.shape[1] != 6 && arr.shape[1] != 8)) {
    std::string shape = "(";
    for (std::size_t i = 0; i < arr.shape.size(); ++i) shape += (i ? ", " : "") + std::to_string(arr.shape[i]);
    throw InputError(path + ": rays must have shape (N, 6) or (N, 8), not " + shape + ")");
  }
  const std::size_t n = arr.shape[0], w = arr.shape[1];
  CastRequest request;
  request.rays.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float* r = &arr.data[i * w];
    const float tmin = w == 8 ? r[6] : kDefaultTmin;
    const float tmax = w == 8 ? r[7] : kDefaultTmax;
    request.rays.push_back(make_ray({r[0], r[1], r[2]}, {r[3], r[4], r[5]}, tmin, tmax));
  }
  try {
    validate(request);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  return request;
}

void run_cast(const CastOptions& opts) {
  const auto start = std::chrono::steady_clock::now();
  const CastRequest request = read_rays(opts.rays);
  Mesh mesh = load_mesh(opts.scene.mesh);
  auto caster = start_caster(opts.scene, mesh);
  const std::size_t n = request.rays.size();
  npy::HitsWriter out(opts.out, {n});
  std::vector<gpu::Hit> hits(n);
  execute(*caster, request, hits);
  std::size_t hit_count = 0;
  for (const gpu::Hit& h : hits) hit_count += h.prim >= 0;
  out.append(hits);
  check_validation(*caster);
  out.commit();
  if (!opts.quiet) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "vkpick cast: " << n << " rays, " << hit_count << " hits, " << s << " s, "
              << caster->describe() << " -> " << opts.out << "\n";
  }
}

}  // namespace

void add_cast_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<CastOptions>();
  CLI::App* cmd = app.add_subcommand("cast", "Nearest hits of arbitrary rays (NPY in, NPY out)");
  cmd->add_option("--mesh", opts->scene.mesh, "Mesh file (.obj) or builtin:NAME")->required();
  cmd->add_option("--rays", opts->rays,
                  "float32 NPY of shape (N, 6): origin, direction (need not be unit); or (N, 8) with tmin, tmax")
      ->required();
  cmd->add_option("--out", opts->out, "Hits NPY to write: shape (N,), dtype t, prim, a, b (a miss: t=inf, prim=-1)")
      ->required();
  add_backend_options(*cmd, opts->scene,
                      "bvh (default) or brute: how the Vulkan backend finds the nearest triangle; "
                      "both give the same answer");
  add_device_option(*cmd, opts->scene.device);
  cmd->add_flag("--quiet", opts->quiet, "No summary line on stderr");
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_cast(*opts); }); });
}

}  // namespace vkpick::cli
