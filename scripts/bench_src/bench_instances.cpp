// scripts/bench-instances' driver: instanced scenes (a two-level BVH) against the same
// triangles flattened into one soup, in one process, figures as one JSON object on stdout.
//
//   vkpick_bench_instances [--update-instances N] [--updates N] [--update-mesh-tris N]
//                          [--memory-instances N] [--memory-mesh-tris N] [--flat-memory-instances
//                          N]
//                          [--frame-instances N] [--frame-mesh-tris N] [--frames N] [--warmup N]
//                          [--size WxH] [--sample N] [--orbit-frames N] [--seed N]
//
// Parts (each skipped with a count of 0):
//   update: --update-instances instances of a UV sphere; each update gives every instance a
//     new random rotation and translation (made before the clock starts); the time of
//     EngineScene::set_instance_transforms alone, median of --updates after 3 warm-up ones.
//     After the last one, a frame's sample of pixels against brute force on the soup.
//   memory: --memory-instances instances of a --memory-mesh-tris UV sphere on a grid (each
//     randomly rotated, unless --memory-no-rotation); the
//     scene's VkpSceneStats against a flat BVH scene of the flattened soup of the first
//     --flat-memory-instances of them (all of them by default), and a frame of picks against
//     brute force on the whole soup on --sample pixels (triangle id and t bits), and against
//     the flat BVH on every pixel when the flat scene holds every instance.
//   frames: --frame-instances moving spheres, a fixed camera; per frame, interleaved:
//     instanced = set_instance_transforms + cast_frame; flattened = flatten the soup at that
//     time on the host + a new flat BVH scene + cast_frame. Both frames compared bit for bit.
//   orbit: builtin:orbit the same way (its own camera at --size), with the host's
//     instance_placements / mesh_at.
//   overhead (with --frames > 0): a 100k-triangle sphere at the origin as one instance with
//     the identity matrix against the same flat scene, 320x240, median of 3 casts, with the
//     camera 2.6, 8 and 26 from the origin (the field of view framing the same).
// The flattening is the engine's contract: world row r = float((M[r][0] x + M[r][1] y) +
// (M[r][2] z + M[r][3])) in double (this file is compiled with -ffp-contract=off), and the
// zero-area rule of to_gpu_triangles on the world vertices.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_common.h"
#include "cast/engine_client.h"
#include "load/open_scene.h"
#include "requests/requests.h"
#include "scene/camera.h"
#include "scene/mesh.h"
#include "scene/scene_instances.h"
#include "shared/raytrace.h"

namespace vkpick::bench {
namespace {

using json = nlohmann::json;

struct Options {
  uint32_t update_instances = 1000, updates = 50, update_mesh_tris = 200;
  uint32_t memory_instances = 10000, memory_mesh_tris = 1000, flat_memory_instances = 0;
  uint32_t frame_instances = 500, frame_mesh_tris = 1000, frames = 5, warmup = 1;
  uint32_t orbit_frames = 5;
  uint32_t width = 640, height = 480, sample = 64, seed = 1;
  bool memory_rotate = true;
};

// The options that take a count, and where each goes.
constexpr std::pair<const char*, uint32_t Options::*> kCountOptions[] = {
    {"--update-instances", &Options::update_instances},
    {"--updates", &Options::updates},
    {"--update-mesh-tris", &Options::update_mesh_tris},
    {"--memory-instances", &Options::memory_instances},
    {"--memory-mesh-tris", &Options::memory_mesh_tris},
    {"--flat-memory-instances", &Options::flat_memory_instances},
    {"--frame-instances", &Options::frame_instances},
    {"--frame-mesh-tris", &Options::frame_mesh_tris},
    {"--frames", &Options::frames},
    {"--warmup", &Options::warmup},
    {"--orbit-frames", &Options::orbit_frames},
    {"--sample", &Options::sample},
    {"--seed", &Options::seed},
};

Options parse(int argc, char** argv) {
  Options o;
  bool flat_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    const auto count = std::find_if(std::begin(kCountOptions), std::end(kCountOptions),
                                    [&](const auto& option) { return a == option.first; });
    if (count != std::end(kCountOptions)) {
      o.*count->second = uint32_t(std::stoul(value()));
      flat_given = flat_given || count->second == &Options::flat_memory_instances;
    } else if (a == "--memory-no-rotation")
      o.memory_rotate = false;
    else if (a == "--size")
      std::tie(o.width, o.height) = parse_size(value());
    else
      throw std::invalid_argument("unknown argument " + a);
  }
  if (!flat_given) o.flat_memory_instances = o.memory_instances;
  o.flat_memory_instances = std::min(o.flat_memory_instances, o.memory_instances);
  return o;
}

// A UV sphere of radius 1 with about `tris` triangles: s slices, k stacks, a fan at each
// pole, 2 s (k - 1) triangles.
std::vector<gpu::Triangle> uv_sphere(uint32_t tris) {
  // The (s, k) nearest `tris`, then nearest s = 2 k.
  uint32_t k = 3, s = 3;
  double best = INFINITY;
  for (uint32_t kk = 3; kk < 2000; ++kk) {
    const uint32_t ss = std::max<uint32_t>(3, uint32_t(std::lround(tris / (2.0 * (kk - 1)))));
    const double score =
        1e4 * std::abs(2.0 * ss * (kk - 1) - tris) + std::abs(double(ss) - 2.0 * kk);
    if (score < best) best = score, k = kk, s = ss;
  }
  Mesh m;
  m.source = "uv-sphere";
  m.object_names = {"sphere"};
  const double pi = 3.14159265358979323846;
  auto at = [&](uint32_t i, uint32_t j) -> uint32_t {  // stack i (1..k-1), slice j
    return 2 + (i - 1) * s + (j % s);
  };
  m.vertices.push_back({0, 1, 0});
  m.vertices.push_back({0, -1, 0});
  for (uint32_t i = 1; i < k; ++i)
    for (uint32_t j = 0; j < s; ++j) {
      const double th = pi * i / k, ph = 2 * pi * j / s;
      m.vertices.push_back(glm::vec3(float(std::sin(th) * std::cos(ph)), float(std::cos(th)),
                                     float(std::sin(th) * std::sin(ph))));
    }
  for (uint32_t j = 0; j < s; ++j) m.triangles.push_back({0, at(1, j + 1), at(1, j)});
  for (uint32_t i = 1; i + 1 < k; ++i)
    for (uint32_t j = 0; j < s; ++j) {
      m.triangles.push_back({at(i, j), at(i, j + 1), at(i + 1, j)});
      m.triangles.push_back({at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)});
    }
  for (uint32_t j = 0; j < s; ++j) m.triangles.push_back({1, at(k - 1, j), at(k - 1, j + 1)});
  m.triangle_object.assign(m.triangles.size(), 0);
  return to_gpu_triangles(m);
}

// A rotation (from a unit quaternion) times uniform scale, then a translation, as a
// row-major 3x4 matrix.
void set_world(VkpInstance& inst, glm::dvec4 q, double scale, glm::dvec3 t) {
  q /= glm::length(q);
  const double x = q.x, y = q.y, z = q.z, w = q.w;
  const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                          {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                          {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 3; ++c) inst.world[row * 4 + c] = scale * r[row][c];
    inst.world[row * 4 + 3] = t[row];
  }
}

glm::dvec4 random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  glm::dvec4 q(n(rng), n(rng), n(rng), n(rng));
  return glm::length(q) > 1e-6 ? q : glm::dvec4(0, 0, 0, 1);
}

// The soup of instances [0, count) of one mesh, flattened by the engine's contract.
std::vector<gpu::Triangle> flatten(std::span<const gpu::Triangle> mesh,
                                   std::span<const VkpInstance> inst, size_t count) {
  std::vector<gpu::Triangle> out(count * mesh.size());
  for (size_t i = 0; i < count; ++i) {
    const double* M = inst[i].world;
    auto wv = [&](const glm::vec4& p) {
      const double x = p.x, y = p.y, z = p.z;
      glm::vec3 v;
      for (int r = 0; r < 3; ++r)
        v[r] = float((M[r * 4 + 0] * x + M[r * 4 + 1] * y) + (M[r * 4 + 2] * z + M[r * 4 + 3]));
      return v;
    };
    gpu::Triangle* o = &out[inst[i].first_triangle];
    for (size_t j = 0; j < mesh.size(); ++j) {
      const glm::vec3 p0 = wv(mesh[j].v0), p1 = wv(mesh[j].v1), p2 = wv(mesh[j].v2);
      const glm::vec3 c = glm::cross(p1 - p0, p2 - p0);
      o[j] = {glm::vec4(p0, c == glm::vec3(0.0f) ? 0.0f : 1.0f), glm::vec4(p1, 0.0f),
              glm::vec4(p2, 0.0f)};
    }
  }
  return out;
}

gpu::View view_of(const json& cam) {
  const CameraSpec spec = parse_camera(cam, "bench camera");
  return make_gpu_view(view_frame_at(spec, 0.0), spec);
}

json look(glm::dvec3 eye, glm::dvec3 at, double fovy, double near_, double far_, uint32_t w,
          uint32_t h) {
  return {{"eye", {eye.x, eye.y, eye.z}},
          {"at", {at.x, at.y, at.z}},
          {"fovy_deg", fovy},
          {"near", near_},
          {"far", far_},
          {"width", w},
          {"height", h}};
}

// Every k-th pixel of the frame, about n of them.
std::vector<uint32_t> sample(uint64_t pixels, uint64_t n) {
  n = std::clamp<uint64_t>(n, 1, pixels);
  std::vector<uint32_t> out(n);
  for (uint64_t i = 0; i < n; ++i) out[i] = uint32_t(i * pixels / n + (pixels / n) / 2);
  return out;
}

json compare_frames(const std::vector<gpu::Hit>& a, const std::vector<gpu::Hit>& b);

// Where an instanced cast's time goes, apart from moving: one mesh of `tris` triangles
// filling the frame, cast as a flat scene and as one instance with the identity matrix
// (the same triangles: the bottom-level walk with its per-triangle double-precision world
// transform, no top-level work to speak of).
// The camera at `dist` from the mesh's centre (the world origin), its field of view
// narrowed to frame the same: the engine's margins grow with the ray origin's magnitude.
json part_overhead(EngineContext& ctx, uint32_t tris, uint32_t runs, double dist) {
  const auto mesh = uv_sphere(tris);
  VkpInstance inst{};
  inst.mesh = 0;
  set_world(inst, {0, 0, 0, 1}, 1.0, {0, 0, 0});
  const VkpMesh vm{mesh.data(), uint32_t(mesh.size())};
  EngineScene one(ctx, std::span(&vm, 1), std::span(&inst, 1), Accel::bvh);
  EngineScene flat(ctx, flatten(mesh, std::span(&inst, 1), 1), Accel::bvh);
  const double fovy =
      2 * std::atan(std::tan(22.5 * 3.14159265358979 / 180) * 2.6 / dist) * 180 / 3.14159265358979;
  const glm::dvec3 eye = glm::dvec3(0, 0.3, 2.6) * (dist / 2.6);
  const gpu::View v = view_of(look(eye, {0, 0, 0}, fovy, dist - 2, dist + 2, 320, 240));
  std::vector<gpu::Hit> a(size_t(v.size.x) * v.size.y), b(a.size());
  std::vector<double> ta, tb;
  for (uint32_t r = 0; r < runs + 1; ++r) {
    auto t = Clock::now();
    one.query_frame(EngineScene::kNearest, v, 0, a);
    const double x = ms_since(t);
    t = Clock::now();
    flat.query_frame(EngineScene::kNearest, v, 0, b);
    const double y = ms_since(t);
    if (r > 0) ta.push_back(x), tb.push_back(y);
  }
  return {{"mesh_triangles", mesh.size()},
          {"camera_distance", dist},
          {"width", v.size.x},
          {"height", v.size.y},
          {"runs", runs},
          {"one_instance_cast_ms", median(ta)},
          {"flat_cast_ms", median(tb)},
          {"ratio", median(tb) > 0 ? median(ta) / median(tb) : 0},
          {"one_instance_retried_rays", one.stats().retried_rays},
          {"flat_retried_rays", flat.stats().retried_rays},
          {"agreement", compare_frames(a, b)}};
}

// Pixels of `frame` (at idx) against `hits`: triangle id and t bits, and the whole hit.
json compare_sample(const std::vector<gpu::Hit>& frame, const std::vector<gpu::Hit>& hits,
                    const std::vector<uint32_t>& idx) {
  uint64_t id_t_bad = 0, hit_bad = 0, hit_pixels = 0;
  for (size_t i = 0; i < idx.size(); ++i) {
    const gpu::Hit& a = frame[idx[i]];
    const gpu::Hit& b = hits[i];
    hit_pixels += a.prim >= 0;
    id_t_bad += a.prim != b.prim || std::memcmp(&a.t, &b.t, sizeof a.t) != 0;
    hit_bad += std::memcmp(&a, &b, sizeof a) != 0;
  }
  return {{"pixels", idx.size()},
          {"hit_pixels", hit_pixels},
          {"id_t_mismatches", id_t_bad},
          {"hit_mismatches", hit_bad},
          {"ok", id_t_bad == 0 && hit_bad == 0}};
}

json compare_frames(const std::vector<gpu::Hit>& a, const std::vector<gpu::Hit>& b) {
  uint64_t bad = 0, hit_pixels = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    hit_pixels += a[i].prim >= 0;
    bad += std::memcmp(&a[i], &b[i], sizeof a[i]) != 0;
  }
  return {{"pixels", a.size()}, {"hit_pixels", hit_pixels}, {"mismatches", bad}, {"ok", bad == 0}};
}

// Brute force on the soup over a sample of the frame's pixels.
json brute_check(EngineContext& ctx, const std::vector<gpu::Triangle>& soup, const gpu::View& v,
                 const std::vector<gpu::Hit>& frame, uint32_t n) {
  EngineScene brute(ctx, soup, Accel::brute);
  const auto idx = sample(frame.size(), n);
  std::vector<glm::uvec2> px(idx.size());
  for (size_t i = 0; i < idx.size(); ++i) px[i] = {idx[i] % v.size.x, idx[i] / v.size.x};
  std::vector<gpu::Hit> hits(idx.size());
  const auto t = Clock::now();
  brute.query_pixels(EngineScene::kNearest, v, px, hits);
  json r = compare_sample(frame, hits, idx);
  r["brute_ms"] = ms_since(t);
  return r;
}

json stats_json(const VkpSceneStats& s) {
  return {{"triangles", s.triangles},
          {"bvh_triangles", s.bvh_triangles},
          {"nodes", s.nodes},
          {"device_bytes", s.device_bytes},
          {"bytes_per_triangle", s.bytes_per_triangle},
          {"build_ms", s.build_ms},
          {"instances", s.instances},
          {"exhaustive_instances", s.exhaustive_instances},
          {"retried_rays", s.retried_rays},
          {"staged", s.staged}};
}

json part_update(EngineContext& ctx, const Options& o) {
  const auto mesh = uv_sphere(o.update_mesh_tris);
  const uint32_t n = o.update_instances;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-30, 30);
  auto random_placements = [&] {
    std::vector<VkpInstance> inst(n);
    for (uint32_t i = 0; i < n; ++i) {
      inst[i].mesh = 0;
      inst[i].first_triangle = uint32_t(i * mesh.size());
      set_world(inst[i], random_quat(rng), 1.0, {u(rng), u(rng), u(rng)});
    }
    return inst;
  };
  const VkpMesh vm{mesh.data(), uint32_t(mesh.size())};
  auto t = Clock::now();
  EngineScene scene(ctx, std::span(&vm, 1), random_placements(), Accel::bvh);
  const double create_ms = ms_since(t);
  const uint32_t warm = 3;
  std::vector<std::vector<VkpInstance>> frames;
  for (uint32_t f = 0; f < warm + o.updates; ++f) frames.push_back(random_placements());
  std::vector<double> times;
  for (uint32_t f = 0; f < frames.size(); ++f) {
    t = Clock::now();
    scene.set_instance_transforms(frames[f]);
    if (f >= warm) times.push_back(ms_since(t));
  }
  std::sort(times.begin(), times.end());
  json r = {{"instances", n},
            {"mesh_triangles", mesh.size()},
            {"updates", o.updates},
            {"create_ms", create_ms},
            {"update_ms_median", median(times)},
            {"update_ms_min", times.empty() ? 0 : times.front()},
            {"update_ms_max", times.empty() ? 0 : times.back()}};
  // The last placements, cast and checked against brute force on the soup.
  const gpu::View v = view_of(look({0, 20, 90}, {0, 0, 0}, 45, 0.1, 300, o.width, o.height));
  std::vector<gpu::Hit> frame(size_t(v.size.x) * v.size.y);
  scene.query_frame(EngineScene::kNearest, v, 0, frame);
  const auto soup = flatten(mesh, frames.back(), n);
  r["agreement"] = {{"brute", brute_check(ctx, soup, v, frame, std::max(o.sample, 256u))}};
  r["stats"] = stats_json(scene.stats());
  return r;
}

json part_memory(EngineContext& ctx, const Options& o) {
  const auto mesh = uv_sphere(o.memory_mesh_tris);
  const uint32_t n = o.memory_instances;
  const uint32_t side = uint32_t(std::ceil(std::sqrt(double(n))));
  std::mt19937_64 rng(o.seed + 1);
  std::vector<VkpInstance> inst(n);
  for (uint32_t i = 0; i < n; ++i) {
    inst[i].mesh = 0;
    inst[i].first_triangle = uint32_t(i * mesh.size());
    const double x = 2.5 * (double(i % side) - 0.5 * (side - 1));
    const double z = 2.5 * (double(i / side) - 0.5 * (side - 1));
    const glm::dvec4 q = random_quat(rng);
    set_world(inst[i], o.memory_rotate ? q : glm::dvec4(0, 0, 0, 1), 1.0, {x, 0, z});
  }
  const VkpMesh vm{mesh.data(), uint32_t(mesh.size())};
  json r = {{"instances", n},
            {"mesh_triangles", mesh.size()},
            {"rotated", o.memory_rotate},
            {"soup_triangles", uint64_t(n) * mesh.size()}};
  auto t = Clock::now();
  EngineScene scene(ctx, std::span(&vm, 1), inst, Accel::bvh);
  r["instanced_create_ms"] = ms_since(t);
  r["instanced"] = stats_json(scene.stats());
  const double extent = 2.5 * side;
  const gpu::View v = view_of(look({0, 0.55 * extent, 0.75 * extent}, {0, 0, 0}, 50, 0.01 * extent,
                                   4 * extent, o.width, o.height));
  std::vector<gpu::Hit> frame(size_t(v.size.x) * v.size.y);
  scene.query_frame(EngineScene::kNearest, v, 0, frame);
  t = Clock::now();
  scene.query_frame(EngineScene::kNearest, v, 0, frame);
  r["instanced_cast_ms"] = ms_since(t);
  json agree;
  {
    t = Clock::now();
    const auto soup = flatten(mesh, inst, n);
    r["flatten_ms"] = ms_since(t);
    agree["brute"] = brute_check(ctx, soup, v, frame, o.sample);
  }
  const uint32_t nf = o.flat_memory_instances;
  if (nf > 0) {
    const auto soup = flatten(mesh, inst, nf);
    t = Clock::now();
    EngineScene flat(ctx, soup, Accel::bvh);
    r["flat_create_ms"] = ms_since(t);
    r["flat_instances"] = nf;
    r["flat"] = stats_json(flat.stats());
    if (nf == n) {
      std::vector<gpu::Hit> ff(frame.size());
      flat.query_frame(EngineScene::kNearest, v, 0, ff);
      t = Clock::now();
      flat.query_frame(EngineScene::kNearest, v, 0, ff);
      r["flat_cast_ms"] = ms_since(t);
      agree["flat_bvh"] = compare_frames(frame, ff);
    }
    const double flat_bytes = double(flat.stats().device_bytes) * double(n) / double(nf);
    r["flat_device_bytes_at_all_instances"] = flat_bytes;
    r["flat_bytes_extrapolated"] = nf != n;
    r["memory_ratio_flat_over_instanced"] = flat_bytes / double(scene.stats().device_bytes);
  }
  r["agreement"] = agree;
  return r;
}

// The timing loop shared by the synthetic moving scene and builtin:orbit: per frame the
// instanced move + cast, then the flattened soup's build + cast, interleaved.
json frames_loop(EngineContext& ctx, EngineScene& inst_scene, const gpu::View& v, uint32_t frames,
                 uint32_t warmup, const std::function<std::vector<VkpInstance>(uint32_t)>& place,
                 const std::function<std::vector<gpu::Triangle>(uint32_t)>& soup_at) {
  std::vector<double> move, icast, itotal, flatten_ms, build, fcast, ftotal;
  std::vector<gpu::Hit> a(size_t(v.size.x) * v.size.y), b(a.size());
  json agree = {{"frames", 0}, {"mismatches", 0}, {"ok", true}};
  uint64_t retried = 0;
  for (uint32_t f = 0; f < warmup + frames; ++f) {
    const auto placements = place(f);
    auto t = Clock::now();
    inst_scene.set_instance_transforms(placements);
    const double m = ms_since(t);
    t = Clock::now();
    inst_scene.query_frame(EngineScene::kNearest, v, 0, a);
    const double c = ms_since(t);
    t = Clock::now();
    const auto soup = soup_at(f);
    const double fl = ms_since(t);
    t = Clock::now();
    EngineScene flat(ctx, soup, Accel::bvh);
    const double bu = ms_since(t);
    t = Clock::now();
    flat.query_frame(EngineScene::kNearest, v, 0, b);
    const double fc = ms_since(t);
    const json cmp = compare_frames(a, b);
    agree["frames"] = agree["frames"].get<uint64_t>() + 1;
    agree["mismatches"] = agree["mismatches"].get<uint64_t>() + cmp["mismatches"].get<uint64_t>();
    agree["hit_pixels_last"] = cmp["hit_pixels"];
    agree["ok"] = agree["ok"].get<bool>() && cmp["ok"].get<bool>();
    retried = inst_scene.stats().retried_rays;
    if (f < warmup) continue;
    move.push_back(m), icast.push_back(c), itotal.push_back(m + c);
    flatten_ms.push_back(fl), build.push_back(bu), fcast.push_back(fc);
    ftotal.push_back(fl + bu + fc);
  }
  json r = {{"width", v.size.x},
            {"height", v.size.y},
            {"frames", frames},
            {"instanced_move_ms", median(move)},
            {"instanced_cast_ms", median(icast)},
            {"instanced_total_ms", median(itotal)},
            {"flat_flatten_ms", median(flatten_ms)},
            {"flat_build_ms", median(build)},
            {"flat_cast_ms", median(fcast)},
            {"flat_total_ms", median(ftotal)},
            {"instanced_retried_rays", retried}};
  const double fc = median(fcast), ft = median(ftotal);
  r["ratio_instanced_total_vs_flat_cast"] = fc > 0 ? median(itotal) / fc : 0;
  r["ratio_instanced_cast_vs_flat_cast"] = fc > 0 ? median(icast) / fc : 0;
  r["ratio_instanced_total_vs_flat_total"] = ft > 0 ? median(itotal) / ft : 0;
  r["agreement"] = agree;
  return r;
}

json part_frames(EngineContext& ctx, const Options& o) {
  const auto mesh = uv_sphere(o.frame_mesh_tris);
  const uint32_t n = o.frame_instances;
  const double R = 1.6 * std::cbrt(double(n));  // the instances' box half-size
  std::mt19937_64 rng(o.seed + 2);
  std::uniform_real_distribution<double> u(-1, 1);
  struct Motion {
    glm::dvec3 base, amp, axis;
    double phase, spin;
  };
  std::vector<Motion> motion(n);
  for (auto& m : motion) {
    m.base = {u(rng) * R, u(rng) * R, u(rng) * R};
    m.amp = {u(rng) * 2, u(rng) * 2, u(rng) * 2};
    m.axis = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)) + glm::dvec3(0, 0, 1e-3));
    m.phase = u(rng) * 3.14159, m.spin = u(rng) * 2;
  }
  auto place = [&](uint32_t f) {
    const double time = 0.1 * f;
    std::vector<VkpInstance> inst(n);
    for (uint32_t i = 0; i < n; ++i) {
      const Motion& m = motion[i];
      inst[i].mesh = 0;
      inst[i].first_triangle = uint32_t(i * mesh.size());
      const double ang = 0.5 * (m.phase + m.spin * time);
      const glm::dvec3 p = m.base + m.amp * std::sin(time + m.phase);
      set_world(inst[i], glm::dvec4(m.axis * std::sin(ang), std::cos(ang)), 1.0, p);
    }
    return inst;
  };
  const VkpMesh vm{mesh.data(), uint32_t(mesh.size())};
  auto t = Clock::now();
  EngineScene scene(ctx, std::span(&vm, 1), place(0), Accel::bvh);
  const double create_ms = ms_since(t);
  const double d = 3.2 * R + 6;
  const gpu::View v =
      view_of(look({0.3 * d, 0.25 * d, d}, {0, 0, 0}, 45, 0.01 * d, 3 * d, o.width, o.height));
  json r = frames_loop(ctx, scene, v, o.frames, o.warmup, place,
                       [&](uint32_t f) { return flatten(mesh, place(f), n); });
  r["instances"] = n;
  r["mesh_triangles"] = mesh.size();
  r["soup_triangles"] = uint64_t(n) * mesh.size();
  r["instanced_create_ms"] = create_ms;
  r["stats"] = stats_json(scene.stats());
  return r;
}

json part_orbit(EngineContext& ctx, const Options& o) {
  const SceneSetup s = open_scene("builtin:orbit", "");
  if (!s.instanced()) throw std::runtime_error("builtin:orbit is not cast as instances");
  const double duration = s.motion ? s.motion->duration() : 1.0;
  const uint32_t total = o.warmup + o.orbit_frames;
  auto tau = [&](uint32_t f) { return duration * double(f) / double(std::max(1u, total)); };
  const auto meshes = instance_meshes(*s.graph);
  std::vector<VkpMesh> vm;
  for (const auto& m : meshes) vm.push_back({m.data(), uint32_t(m.size())});
  auto place = [&](uint32_t f) { return instance_placements(*s.graph, s.world_at(tau(f))); };
  EngineScene scene(ctx, vm, place(0), Accel::bvh);
  // Its own camera at time 0 (fixed, so that only the triangles move), at --size.
  CameraSpec cam = s.camera;
  cam.width = o.width;
  cam.height = o.height;
  const gpu::View v = make_gpu_view(view_frame_at(cam, 0.0), cam);
  json r = frames_loop(ctx, scene, v, o.orbit_frames, o.warmup, place,
                       [&](uint32_t f) { return to_gpu_triangles(s.mesh_at(tau(f))); });
  r["instances"] = place(0).size();
  r["meshes"] = meshes.size();
  r["soup_triangles"] = s.mesh.triangles.size();
  r["note"] = "flattened soup from SceneSetup::mesh_at (the host's flatten), its time included";
  return r;
}

json run(const Options& o) {
  json out;
  EngineContext ctx(device_choice_from(""));
  out["device"] = ctx.device_info().name;
  const auto t = Clock::now();
  if (o.update_instances > 0) out["update"] = part_update(ctx, o);
  std::cerr << "bench-instances: update done (" << ms_since(t) / 1000 << " s)\n";
  if (o.memory_instances > 0) out["memory"] = part_memory(ctx, o);
  std::cerr << "bench-instances: memory done (" << ms_since(t) / 1000 << " s)\n";
  if (o.frame_instances > 0 && o.frames > 0) out["frames"] = part_frames(ctx, o);
  std::cerr << "bench-instances: frames done (" << ms_since(t) / 1000 << " s)\n";
  if (o.orbit_frames > 0) out["orbit"] = part_orbit(ctx, o);
  if (o.frames > 0)
    for (const double dist : {2.6, 8.0, 26.0}) {
      out["overhead"].push_back(part_overhead(ctx, 100000, 3, dist));
      std::cerr << "bench-instances: overhead at distance " << dist << " done ("
                << ms_since(t) / 1000 << " s)\n";
    }
  std::cerr << "bench-instances: orbit done (" << ms_since(t) / 1000 << " s)\n";
  out["validation_messages"] = ctx.validation_messages();
  return out;
}

}  // namespace
}  // namespace vkpick::bench

VKPICK_BENCH_MAIN("vkpick_bench_instances")
