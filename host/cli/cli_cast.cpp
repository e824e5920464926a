// `vkpick cast`: the nearest hit of arbitrary rays, one-shot, NPY in and out.
//   in:  (N, 6) float32 or float64 origin + direction (Open3D's ray layout), or (N, 8)
//        with tmin, tmax; world coordinates (the origins less the scene origin in double)
//   out: shape (N,) of the hit dtype [('t','<f4'),('prim','<i4'),('a','<f4'),('b','<f4')];
//        --hits K: (N, K) of it, each row in (t, triangle) order, then misses; --hits all:
//        (N, max_hits), rows cut at --max-hits (--truncated T.npy, an (N,) uint8, says
//        which); --query any: (N,) uint8, 1 where some triangle is in [tmin, tmax]
// A direction need not be unit (t is in units of its length); tmin defaults to 0 and
// tmax to +inf. NaN anywhere, an infinite origin or direction, or a zero direction is an
// error naming the ray.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>

#include "base/errors.h"
#include "base/json_text.h"
#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "io/npy.h"
#include "load/open_scene.h"
#include "requests/executors.h"

namespace vkpick::cli {

namespace {

struct CastOptions {
  SceneOptions scene;
  std::string rays, out, truncated;
  bool quiet = false;
  QueryOptions query;
  double time = 0.0;
};

npy::FloatArray read_ray_array(const std::string& path) {
  npy::FloatArray arr = npy::read_floats(path);
  if (arr.shape.size() != 2 || (arr.shape[1] != 6 && arr.shape[1] != 8)) {
    std::string shape = "(";
    for (std::size_t i = 0; i < arr.shape.size(); ++i)
      shape += (i ? ", " : "") + std::to_string(arr.shape[i]);
    throw InputError(path + ": rays must have shape (N, 6) or (N, 8), not " + shape + ")");
  }
  return arr;
}

// The rays in world coordinates, their origins moved to the scene origin in double and
// each number rounded once to float (float32 files: exactly the file's floats when the
// origin is (0, 0, 0)).
CastRequest make_request(const std::string& path, const npy::FloatArray& arr,
                         const glm::dvec3& origin, const HitsSpec& spec) {
  const std::size_t n = arr.shape[0], w = arr.shape[1];
  CastRequest request;
  request.hits = spec;
  request.rays.reserve(n);
  const bool exact = !arr.float64 && origin == glm::dvec3(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    float r[8];
    for (std::size_t k = 0; k < w; ++k) {
      const double v = arr.at(i * w + k) - (k < 3 ? origin[static_cast<int>(k)] : 0.0);
      r[k] = exact ? arr.data[i * w + k] : static_cast<float>(v);
      if (std::isfinite(v) && !std::isfinite(r[k]))
        throw InputError(path + ": ray " + std::to_string(i) + ": value " + std::to_string(k) +
                         " (" + shortest_text(arr.at(i * w + k)) + ") is out of float range" +
                         (k < 3 ? " as an offset from the scene origin" : ""));
    }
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
  const HitsSpec spec = hits_spec(opts.query);
  if (!opts.truncated.empty() && spec.mode != HitsSpec::Mode::all)
    throw InputError("--truncated applies to --hits all only");
  const npy::FloatArray rays = read_ray_array(opts.rays);
  if (!std::isfinite(opts.time)) throw InputError("--time must be a finite number of seconds");
  // An animated scene is cast as its triangles at --time.
  SceneSetup scene =
      open_mesh(opts.scene.mesh, opts.scene.animation, parse_origin(opts.scene.origin));
  const CastRequest request = make_request(opts.rays, rays, scene.mesh.origin, spec);
  print_animation_note(scene);
  if (scene.moves()) scene.mesh = scene.mesh_at(opts.time);
  const Mesh& mesh = scene.mesh;
  auto caster = start_scene_caster(opts.scene, scene, opts.time, mesh);
  const std::size_t n = request.rays.size();
  const std::size_t slots = spec.query().slots;
  std::vector<gpu::Hit> hits(n * slots);
  execute(*caster, request, hits);
  std::size_t hit_count = 0, cut = 0;
  if (spec.mode == HitsSpec::Mode::any) {
    std::vector<std::uint8_t> any(n);
    for (std::size_t i = 0; i < n; ++i) any[i] = hits[i].prim >= 0;
    hit_count = static_cast<std::size_t>(std::count(any.begin(), any.end(), 1));
    check_validation(*caster);
    npy::write_uint8(opts.out, {n}, any);
  } else if (!spec.lists()) {
    for (const gpu::Hit& h : hits) hit_count += h.prim >= 0;
    npy::HitsWriter out(opts.out, {n});
    out.append(hits);
    check_validation(*caster);
    out.commit();
  } else {
    // Rows of `width` hits: K, or max_hits (the query's extra slot, which only tells
    // whether the cap cut the list, is dropped).
    const std::size_t width = spec.mode == HitsSpec::Mode::all ? spec.max_hits : spec.k;
    npy::HitsWriter out(opts.out, {n, width});
    std::vector<std::uint8_t> truncated(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::span<const gpu::Hit> mine = std::span(hits).subspan(i * slots, slots);
      const RayHits list = ray_hits(spec, mine);
      hit_count += list.hits.size();
      truncated[i] = list.truncated;
      cut += list.truncated;
      out.append(mine.first(width));
    }
    check_validation(*caster);
    if (!opts.truncated.empty()) npy::write_uint8(opts.truncated, {n}, truncated);
    out.commit();
  }
  if (!opts.quiet) {
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "vkpick cast: " << n << " rays, " << hit_count << " hits";
    if (spec.mode == HitsSpec::Mode::any) std::cerr << " (rays that hit something)";
    if (spec.mode == HitsSpec::Mode::all)
      std::cerr << ", " << cut << " truncated at --max-hits " << spec.max_hits;
    std::cerr << ", " << s << " s, " << caster->describe() << " -> " << opts.out << "\n";
  }
}

}  // namespace

void add_cast_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<CastOptions>();
  CLI::App* cmd = app.add_subcommand(
      "cast", "Nearest hits (or K, all, any) of arbitrary rays (NPY in, NPY out)");
  cmd->add_option("--mesh", opts->scene.mesh,
                  "Mesh file (.obj, .ply, .stl, .gltf, .glb) or builtin:NAME")
      ->required();
  add_animation_option(*cmd, opts->scene.animation);
  add_origin_option(*cmd, opts->scene.origin);
  cmd->add_option("--time", opts->time,
                  "The time tau in seconds the animated scene (--animation) is cast at (default 0; "
                  "a static scene is the same at every time)");
  cmd->add_option("--rays", opts->rays,
                  "float32 or float64 NPY of shape (N, 6): origin, direction (need not be unit); "
                  "or (N, 8) with tmin, tmax; world coordinates (--origin is subtracted in double)")
      ->required();
  cmd->add_option("--out", opts->out,
                  "Hits NPY to write: shape (N,), dtype t, prim, a, b (a miss: t=inf, prim=-1); "
                  "(N, K) with --hits K, (N, max_hits) with --hits all; with --query any an (N,) "
                  "uint8, 1 where the ray hits")
      ->required();
  add_query_options(*cmd, opts->query);
  cmd->add_option("--truncated", opts->truncated,
                  "With --hits all: also write an (N,) uint8 NPY, 1 where a ray had more hits "
                  "than --max-hits (its row holds the first max_hits)");
  add_backend_options(*cmd, opts->scene,
                      "bvh (default) or brute: how the Vulkan backend finds the nearest triangle; "
                      "both give the same answer");
  add_device_option(*cmd, opts->scene.device);
  cmd->add_flag("--quiet", opts->quiet, "No summary line on stderr");
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_cast(*opts); }); });
}

}  // namespace vkpick::cli
