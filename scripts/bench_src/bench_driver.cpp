// scripts/bench's driver: one scene, every contender on the same primary rays in this one
// process, figures as one JSON object on stdout. scripts/bench runs it per scene, prints
// the table and writes bench.json.
//
//   vkpick_bench --mesh SPEC [--size WxH ...] [--frames N] [--warmup N] [--threads N]
//                [--brute-budget TESTS] [--reference-budget TESTS] [--no-embree]
//                [--no-queries] [--framing far|close|both] [--no-incoherent]
//                [--rays-dir DIR] [--seed N]
//
// Framings: far (a builtin scene's own camera; a mesh's bounding sphere fitted in a
// 40-degree camera) and close (the far camera narrowed and re-aimed, step by step, until
// a low-resolution cast at every size's aspect hits at least 60% of the pixels; a camera
// that already does is kept). Each framing gets its own rows; the queries run on the far
// one only. On the close frames the incoherent workload: one cosine-distributed bounce
// ray from each hit (fixed seed), cast by vkpick's arbitrary-ray path (cast_rays, as
// `vkpick cast`) and Embree rtcIntersect1; with --rays-dir they are also written there
// as the (N, 8) float32 NPY `vkpick cast --rays` reads.
//
// Contenders: vkpick's Vulkan BVH path (whole frames, cast_frame), its brute-force path
// and the CPU reference (both brute force, so on an even sample of the frame's pixels
// sized to about TESTS ray-triangle tests), Embree 3 rtcIntersect1 and coherent
// rtcIntersect8 (whole frames, same rays and clip). Then the queries beyond the nearest
// hit on the same frames: occlusion (vkpick QUERY_ANY against rtcOccluded1) and the
// first 4 hits (QUERY_HITS with 4 slots against rtcIntersect1 with a collecting
// intersection filter). Times are medians of --frames runs after --warmup runs.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agreement.h"
#include "bench_common.h"
#include "cast/engine_client.h"
#include "cast/reference.h"
#include "embree_caster.h"
#include "load/builtin_scenes.h"
#include "load/load_mesh.h"
#include "scene/camera.h"
#include "scene/mesh.h"
#include "shared/raytrace.h"

namespace vkpick::bench {
namespace {

using json = nlohmann::json;

// Median wall milliseconds of `runs` calls after `warmup` calls.
double timed(int warmup, int runs, const std::function<void()>& f) {
  for (int i = 0; i < warmup; ++i) f();
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const auto start = Clock::now();
    f();
    t.push_back(ms_since(start));
  }
  return median(t);
}

struct Options {
  std::string mesh;
  std::vector<std::pair<uint32_t, uint32_t>> sizes;
  int frames = 5, warmup = 1;
  unsigned threads = 2;
  double brute_budget = 3e8, reference_budget = 1.5e8;
  bool embree = true, queries = true, incoherent = true;
  std::vector<std::string> framings = {"far", "close"};
  std::string rays_dir;
  uint32_t seed = 1;
};

// The K of the first-K-hits rows.
constexpr uint32_t kHits = 4;

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--mesh")
      o.mesh = value();
    else if (a == "--size")
      o.sizes.push_back(parse_size(value()));
    else if (a == "--frames")
      o.frames = std::stoi(value());
    else if (a == "--warmup")
      o.warmup = std::stoi(value());
    else if (a == "--threads")
      o.threads = unsigned(std::stoul(value()));
    else if (a == "--brute-budget")
      o.brute_budget = std::stod(value());
    else if (a == "--reference-budget")
      o.reference_budget = std::stod(value());
    else if (a == "--no-embree")
      o.embree = false;
    else if (a == "--no-queries")
      o.queries = false;
    else if (a == "--no-incoherent")
      o.incoherent = false;
    else if (a == "--rays-dir")
      o.rays_dir = value();
    else if (a == "--seed")
      o.seed = uint32_t(std::stoul(value()));
    else if (a == "--framing") {
      const std::string v = value();
      if (v == "both")
        o.framings = {"far", "close"};
      else if (v == "far" || v == "close")
        o.framings = {v};
      else
        throw std::invalid_argument("--framing takes far, close or both");
    } else
      throw std::invalid_argument("unknown argument " + a);
  }
  if (o.mesh.empty()) throw std::invalid_argument("--mesh is required");
  if (o.sizes.empty()) o.sizes = {{640, 480}, {1920, 1080}};
  return o;
}

// The camera as JSON: a builtin scene's own, or one framing a mesh file's bounding sphere
// from the front (+z), slightly raised, with a 40 degree vertical field of view.
json camera_json(const std::string& spec, const Mesh& mesh) {
  if (spec.rfind("builtin:", 0) == 0) return make_builtin(spec.substr(8)).camera.source;
  const auto [lo, hi] = mesh_bounds(mesh);
  const glm::vec3 c = 0.5f * (lo + hi);
  const float r = 0.5f * glm::length(hi - lo);
  const float dist = 1.15f * r / std::sin(glm::radians(20.0f));
  const glm::vec3 eye = c + dist * glm::normalize(glm::vec3(0.3f, 0.25f, 1.0f));
  return {{"eye", {eye.x, eye.y, eye.z}},
          {"at", {c.x, c.y, c.z}},
          {"fovy_deg", 40.0},
          {"near", 0.01 * dist},
          {"far", dist + 2 * r},
          {"width", 1},
          {"height", 1}};
}

gpu::View view_at(json cam, uint32_t w, uint32_t h) {
  cam["width"] = w;
  cam["height"] = h;
  const CameraSpec spec = parse_camera(cam, "bench camera");
  return make_gpu_view(view_frame_at(spec, 0.0), spec);
}

// The close framing's target: at least this fraction of the pixels hit.
constexpr double kCloseHitFraction = 0.6;

// Hit fraction of a low-resolution cast (width 192, the size's aspect) of `cam`; adds the
// unit directions of the hit pixels' rays to dir_sum.
double probe(const json& cam, EngineScene& bvh, uint32_t w, uint32_t h, glm::dvec3& dir_sum) {
  const uint32_t pw = 192, ph = std::max<uint32_t>(1, uint32_t(std::lround(192.0 * h / w)));
  const gpu::View v = view_at(cam, pw, ph);
  std::vector<gpu::Hit> f(size_t(pw) * ph);
  bvh.query_frame(EngineScene::kNearest, v, 0, f);
  uint64_t hits = 0;
  for (uint32_t y = 0; y < ph; ++y)
    for (uint32_t x = 0; x < pw; ++x) {
      if (f[size_t(y) * pw + x].prim < 0) continue;
      ++hits;
      glm::vec3 o, d;
      float ds;
      gpu::pixel_ray(v, x, y, o, d, ds);
      dir_sum += glm::dvec3(d);
    }
  return double(hits) / double(f.size());
}

// The close framing: from the far camera, while a probe at some size's aspect hits fewer
// than kCloseHitFraction of the pixels, aim at the mean direction of the hit pixels' rays
// (the eye stays, the look-at point keeps its distance) and narrow the field of view to
// 0.85 of it. Deterministic: the same scene gives the same camera. steps: how many.
json close_camera(json cam, EngineScene& bvh,
                  const std::vector<std::pair<uint32_t, uint32_t>>& sizes, int& steps) {
  const bool animated = cam.contains("a0");
  for (steps = 0; steps < 60; ++steps) {
    glm::dvec3 dir_sum(0);
    double worst = 1;
    for (const auto& [w, h] : sizes) worst = std::min(worst, probe(cam, bvh, w, h, dir_sum));
    if (worst >= kCloseHitFraction) return cam;
    if (glm::length(dir_sum) == 0)
      throw std::runtime_error("close framing: the camera sees nothing");
    const auto vec = [](const json& j) { return glm::dvec3(j[0], j[1], j[2]); };
    const glm::dvec3 eye = vec(cam[animated ? "o0" : "eye"]);
    const glm::dvec3 at = vec(cam[animated ? "a0" : "at"]);
    const glm::dvec3 aim = eye + glm::length(at - eye) * glm::normalize(dir_sum);
    const json a = {aim.x, aim.y, aim.z};
    if (animated)
      cam["a0"] = cam["a1"] = a;
    else
      cam["at"] = a;
    if (cam.contains("fovy_deg")) {
      cam["fovy_deg"] = 0.85 * cam["fovy_deg"].get<double>();
    } else {
      for (const char* k : {"l", "r", "b", "t"})
        cam["frustum"][k] = 0.85 * cam["frustum"][k].get<double>();
    }
  }
  throw std::runtime_error("close framing: no camera hits 60% of the pixels after 60 steps");
}

// The incoherent workload: from each hit of the frame (row-major pixel order), one
// bounce ray. Origin: the hit point (from the barycentrics) pushed off the surface along
// the triangle's geometric normal, turned to face the incoming ray, by 1e-4 times the
// point's largest coordinate or its distance t, whichever is larger. Direction: cosine-
// distributed around that normal, unit length, from a Mersenne twister seeded with
// `seed` (its raw 32-bit outputs turned into floats here, so any standard library makes
// the same rays). tmin 0, tmax +inf.
std::vector<gpu::Ray> bounce_rays(const gpu::View& view, std::span<const gpu::Triangle> tris,
                                  const std::vector<gpu::Hit>& frame, uint32_t seed) {
  std::mt19937 rng(seed);
  auto uniform = [&] { return float(rng() >> 8) * 0x1p-24f; };
  std::vector<gpu::Ray> rays;
  const uint32_t w = view.size.x;
  for (size_t i = 0; i < frame.size(); ++i) {
    const gpu::Hit& hit = frame[i];
    if (hit.prim < 0) continue;
    glm::vec3 o, d;
    float ds;
    gpu::pixel_ray(view, uint32_t(i % w), uint32_t(i / w), o, d, ds);
    const gpu::Triangle& tri = tris[size_t(hit.prim)];
    const glm::vec3 v0(tri.v0), v1(tri.v1), v2(tri.v2);
    const glm::vec3 p = v0 + hit.a * (v1 - v0) + hit.b * (v2 - v0);
    glm::vec3 n = glm::normalize(glm::cross(v1 - v0, v2 - v0));
    if (glm::dot(n, d) > 0) n = -n;
    const float scale = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z), hit.t});
    const glm::vec3 origin = p + 1e-4f * scale * n;
    // An orthonormal basis around n (Duff et al. 2017).
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z), b = n.x * n.y * a;
    const glm::vec3 b1(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    const glm::vec3 b2(b, sign + n.y * n.y * a, -n.y);
    const float u1 = uniform(), u2 = uniform();
    const float r = std::sqrt(u1), phi = 6.2831853f * u2;
    const glm::vec3 dir = glm::normalize(r * std::cos(phi) * b1 + r * std::sin(phi) * b2 +
                                         std::sqrt(std::max(0.0f, 1.0f - u1)) * n);
    rays.push_back(gpu::Ray{glm::vec4(origin, 0.0f), glm::vec4(dir, INFINITY)});
  }
  return rays;
}

// The rays as the (N, 8) little-endian float32 NPY `vkpick cast --rays` reads: origin,
// direction, tmin, tmax.
void write_rays_npy(const std::string& path, std::span<const gpu::Ray> rays) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                       std::to_string(rays.size()) + ", 8), }";
  const size_t total = (10 + header.size() + 1 + 63) / 64 * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header += '\n';
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  const uint16_t len = uint16_t(header.size());
  f.write("\x93NUMPY\x01\x00", 8);
  const char len_le[2] = {char(len & 0xff), char(len >> 8)};
  f.write(len_le, 2);
  f << header;
  for (const gpu::Ray& r : rays) {
    const float v[8] = {r.origin.x,    r.origin.y,    r.origin.z, r.direction.x,
                        r.direction.y, r.direction.z, r.origin.w, r.direction.w};
    f.write(reinterpret_cast<const char*>(v), sizeof v);
  }
  if (!f.flush()) throw std::runtime_error("writing " + path + " failed");
}

// A scene spec as a file name: its last path component, other characters than [A-Za-z0-9.-]
// as '_'.
std::string file_stem(const std::string& spec) {
  std::string s =
      spec.substr(spec.find_last_of('/') == std::string::npos ? 0 : spec.find_last_of('/') + 1);
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-') c = '_';
  return s;
}

// Every k-th pixel of the frame, about n of them.
std::vector<uint32_t> sample(uint64_t pixels, uint64_t n) {
  n = std::clamp<uint64_t>(n, 1, pixels);
  std::vector<uint32_t> out(n);
  for (uint64_t i = 0; i < n; ++i) out[i] = uint32_t(i * pixels / n + (pixels / n) / 2);
  return out;
}

std::vector<glm::uvec2> as_xy(const std::vector<uint32_t>& idx, uint32_t w) {
  std::vector<glm::uvec2> xy(idx.size());
  for (size_t i = 0; i < idx.size(); ++i) xy[i] = {idx[i] % w, idx[i] / w};
  return xy;
}

double mrays(uint64_t rays, double ms) {
  return ms > 0 ? double(rays) / ms / 1e3 : 0;
}

uint64_t bit_mismatches(const std::vector<gpu::Hit>& frame, const std::vector<gpu::Hit>& hits,
                        const std::vector<uint32_t>& idx) {
  uint64_t n = 0;
  for (size_t i = 0; i < idx.size(); ++i)
    n += std::memcmp(&frame[idx[i]], &hits[i], sizeof(gpu::Hit)) != 0;
  return n;
}

// What every framing and size of one scene is cast by: vkpick's scenes and Embree's, on the
// same triangles.
struct Contenders {
  const std::vector<gpu::Triangle>& tris;
  EngineScene& bvh;
  EngineScene* brute;           // null without a brute-force budget
  EmbreeScene* embree;          // null with --no-embree
  EmbreeScene* embree_collect;  // null with --no-embree or --no-queries
};

// Every run casts a view the engine has not seen, as each frame of an animation is, so
// per-view work (the screen-tile bins) is in every time: eye.w, which no shader reads,
// is the run's number.
struct FreshViews {
  gpu::View view;
  float run = 0.0f;
  gpu::View operator()() {
    gpu::View v = view;
    v.eye.w = ++run;
    return v;
  }
};

// An even sample of the frame's pixels sized to about `budget` ray-triangle tests (every
// ray tests every triangle): their indices into the frame, their (x, y), room for their hits.
struct PixelSample {
  std::vector<uint32_t> idx;
  std::vector<glm::uvec2> xy;
  std::vector<gpu::Hit> hits;
};
PixelSample pixel_sample(double budget, const Contenders& c, uint64_t pixels, uint32_t w) {
  PixelSample s;
  s.idx = sample(pixels, uint64_t(budget / double(c.tris.size())));
  s.xy = as_xy(s.idx, w);
  s.hits.resize(s.xy.size());
  return s;
}

// vkpick's brute-force path on an even sample of the frame's pixels (the brute budget): the
// BVH's answers must be its bits.
void sampled_brute(const Options& o, const Contenders& c, const gpu::View& view,
                   const std::vector<gpu::Hit>& frame, uint32_t w, json& r, json& agree) {
  PixelSample s = pixel_sample(o.brute_budget, c, frame.size(), w);
  std::vector<glm::uvec2> warm(s.xy.begin(), s.xy.begin() + std::min<size_t>(s.xy.size(), 64));
  std::vector<gpu::Hit> warm_hits(warm.size());
  c.brute->query_pixels(EngineScene::kNearest, view, warm, warm_hits);
  const double ms =
      timed(0, 1, [&] { c.brute->query_pixels(EngineScene::kNearest, view, s.xy, s.hits); });
  r["vk_brute_rays"] = s.xy.size();
  r["vk_brute_mrays"] = mrays(s.xy.size(), ms);
  agree["vk_brute"] = compare_hits(view, c.tris, frame, s.hits, s.idx).to_json();
  agree["vk_brute"]["bit_mismatches"] = bit_mismatches(frame, s.hits, s.idx);
  agree["vk_brute"]["ok"] = bit_mismatches(frame, s.hits, s.idx) == 0;
}

// The CPU reference on an even sample of the frame's pixels (the reference budget).
void sampled_reference(const Options& o, const Contenders& c, const gpu::View& view,
                       const std::vector<gpu::Hit>& frame, uint32_t w, json& r, json& agree) {
  PixelSample s = pixel_sample(o.reference_budget, c, frame.size(), w);
  const double ms =
      timed(0, 1, [&] { reference_cast_pixels(c.tris, view, s.xy, s.hits, o.threads); });
  r["cpu_reference_rays"] = s.xy.size();
  r["cpu_reference_mrays"] = mrays(s.xy.size(), ms);
  agree["cpu_reference"] = compare_hits(view, c.tris, frame, s.hits, s.idx).to_json();
}

// Embree's rtcIntersect1 and coherent rtcIntersect8 on the whole frame; returns the
// rtcIntersect1 hits (the occlusion query compares against them).
std::vector<gpu::Hit> embree_frames(const Options& o, const Contenders& c, const gpu::View& view,
                                    const std::vector<gpu::Hit>& frame, double vk_ms, json& r,
                                    json& agree) {
  const uint64_t pixels = frame.size();
  std::vector<gpu::Hit> e1, e8;
  const double ms1 = timed(o.warmup, o.frames, [&] { c.embree->cast_frame(view, false, e1); });
  const double ms8 = timed(o.warmup, o.frames, [&] { c.embree->cast_frame(view, true, e8); });
  r["embree1_mrays"] = mrays(pixels, ms1);
  r["embree8_mrays"] = mrays(pixels, ms8);
  r["ratio_vs_embree1"] = ms1 > 0 ? ms1 / vk_ms : 0;
  r["ratio_vs_embree8"] = ms8 > 0 ? ms8 / vk_ms : 0;
  agree["embree1"] = compare_hits(view, c.tris, frame, e1).to_json();
  agree["embree8"] = compare_hits(view, c.tris, frame, e8).to_json();
  return e1;
}

// The incoherent workload: one bounce ray from each hit of the frame, cast by vkpick's
// arbitrary-ray path, brute force (a sample) and Embree rtcIntersect1.
json incoherent(const Options& o, const Contenders& c, const gpu::View& view,
                const std::vector<gpu::Hit>& frame, uint32_t w, uint32_t h, json& agree) {
  const auto rays = bounce_rays(view, c.tris, frame, o.seed);
  json inc;
  inc["rays"] = rays.size();
  inc["seed"] = o.seed;
  if (!o.rays_dir.empty()) {
    const std::string path =
        (std::filesystem::path(o.rays_dir) /
         (file_stem(o.mesh) + "-" + std::to_string(w) + "x" + std::to_string(h) + "-bounce.npy"))
            .string();
    write_rays_npy(path, rays);
    inc["rays_npy"] = path;
  }
  std::vector<gpu::Hit> vk_hits(rays.size());
  const double inc_ms =
      timed(o.warmup, o.frames, [&] { c.bvh.query_rays(EngineScene::kNearest, rays, vk_hits); });
  inc["vk_ms"] = inc_ms;
  inc["vk_mrays"] = mrays(rays.size(), inc_ms);
  inc["hit_fraction"] = rays.empty() ? 0.0
                                     : double(std::count_if(vk_hits.begin(), vk_hits.end(),
                                                            [](auto& x) { return x.prim >= 0; })) /
                                           double(rays.size());
  if (c.brute && !rays.empty()) {
    // Brute force on an even sample of the bounce rays (the frame's brute budget): the
    // BVH's answers must be its bits.
    const auto idx = sample(rays.size(), uint64_t(o.brute_budget / double(c.tris.size())));
    std::vector<gpu::Ray> some(idx.size());
    for (size_t i = 0; i < idx.size(); ++i) some[i] = rays[idx[i]];
    std::vector<gpu::Hit> bh(some.size());
    c.brute->query_rays(EngineScene::kNearest, some, bh);
    json b;
    b["rays"] = some.size();
    b["bit_mismatches"] = bit_mismatches(vk_hits, bh, idx);
    b["ok"] = b["bit_mismatches"].get<uint64_t>() == 0;
    agree["incoherent_vk_brute"] = b;
  }
  if (c.embree) {
    std::vector<gpu::Hit> e_hits;
    const double e_ms = timed(o.warmup, o.frames, [&] { c.embree->cast_rays(rays, e_hits); });
    inc["embree1_mrays"] = mrays(rays.size(), e_ms);
    inc["ratio_vs_embree1"] = e_ms > 0 ? e_ms / inc_ms : 0;
    agree["incoherent_embree1"] = compare_ray_hits(rays, c.tris, vk_hits, e_hits).to_json();
  }
  return inc;
}

// The queries beyond the nearest hit on the frame: occlusion (any hit) and the first kHits
// hits, each against the nearest hit and Embree's (`e1` its rtcIntersect1 frame).
void queries(const Options& o, const Contenders& c, FreshViews& fresh,
             const std::vector<gpu::Hit>& frame, const std::vector<gpu::Hit>& e1, json& r,
             json& agree) {
  const gpu::View& view = fresh.view;
  const uint64_t pixels = frame.size();
  // Occlusion: one slot a pixel, a hit (prim >= 0) where anything is in the interval.
  std::vector<gpu::Hit> any(pixels);
  const VkpQuery any_query{gpu::QUERY_ANY, 1};
  const double any_ms =
      timed(o.warmup, o.frames, [&] { c.bvh.query_frame(any_query, fresh(), 0, any); });
  r["vk_any_mrays"] = mrays(pixels, any_ms);
  std::vector<uint8_t> vk_occluded(pixels);
  for (uint64_t i = 0; i < pixels; ++i) vk_occluded[i] = any[i].prim >= 0;
  // The same triangle test decides both: occluded exactly where the nearest hit is.
  {
    Agreement self;
    for (uint64_t i = 0; i < pixels; ++i) {
      ++self.rays;
      if (bool(vk_occluded[i]) == (frame[i].prim >= 0))
        ++self.same;
      else
        ++self.bad;
    }
    agree["vk_any_vs_nearest"] = self.to_json();
  }
  // The first kHits hits, kHits slots a pixel.
  std::vector<gpu::Hit> list(pixels * kHits);
  const VkpQuery hits_query{gpu::QUERY_HITS, kHits};
  const double hits_ms =
      timed(o.warmup, o.frames, [&] { c.bvh.query_frame(hits_query, view, 0, list); });
  r["hits_k"] = kHits;
  r["vk_hits_mrays"] = mrays(pixels, hits_ms);
  uint64_t listed = 0;
  for (const gpu::Hit& x : list) listed += x.prim >= 0;
  r["hits_per_ray"] = double(listed) / double(pixels);
  // Slot 0 of the list is the nearest hit.
  {
    Agreement first;
    for (uint64_t i = 0; i < pixels; ++i) {
      ++first.rays;
      if (std::memcmp(&list[i * kHits], &frame[i], sizeof(gpu::Hit)) == 0)
        ++first.same;
      else
        ++first.bad;
    }
    agree["vk_hits_first_vs_nearest"] = first.to_json();
  }
  if (c.embree) {
    std::vector<uint8_t> e_occluded;
    const double occ_ms =
        timed(o.warmup, o.frames, [&] { c.embree->occluded_frame(view, e_occluded); });
    r["embree_occluded1_mrays"] = mrays(pixels, occ_ms);
    r["ratio_any_vs_embree"] = occ_ms > 0 ? occ_ms / any_ms : 0;
    agree["embree_occluded1"] =
        compare_occlusion(view, c.tris, frame, e1, vk_occluded, e_occluded).to_json();
    std::vector<gpu::Hit> e_list;
    const double ek_ms =
        timed(o.warmup, o.frames, [&] { c.embree_collect->hits_frame(view, kHits, e_list); });
    r["embree_hits_mrays"] = mrays(pixels, ek_ms);
    r["ratio_hits_vs_embree"] = ek_ms > 0 ? ek_ms / hits_ms : 0;
    agree["embree_hits"] = compare_hit_lists(view, c.tris, kHits, list, e_list).to_json();
  }
}

// One framing at one size: vkpick's BVH path on whole frames, then every other contender
// and query against its answers.
json run_size(const Options& o, const Contenders& c, const std::string& framing, const json& fcam,
              uint32_t w, uint32_t h) {
  json r;
  const gpu::View view = view_at(fcam, w, h);
  const uint64_t pixels = uint64_t(w) * h;
  r["framing"] = framing;
  r["width"] = w;
  r["height"] = h;
  std::vector<gpu::Hit> frame(pixels);
  FreshViews fresh{view};
  const double vk_ms = timed(o.warmup, o.frames,
                             [&] { c.bvh.query_frame(EngineScene::kNearest, fresh(), 0, frame); });
  r["vk_bvh_ms"] = vk_ms;
  r["vk_bvh_mrays"] = mrays(pixels, vk_ms);
  r["hit_fraction"] =
      double(std::count_if(frame.begin(), frame.end(), [](auto& x) { return x.prim >= 0; })) /
      double(pixels);
  r["retried_rays"] = c.bvh.stats().retried_rays;
  json agree;
  if (c.brute) sampled_brute(o, c, view, frame, w, r, agree);
  if (o.reference_budget > 0) sampled_reference(o, c, view, frame, w, r, agree);
  std::vector<gpu::Hit> e1;
  if (c.embree) e1 = embree_frames(o, c, view, frame, vk_ms, r, agree);
  if (o.incoherent && framing == "close")
    r["incoherent"] = incoherent(o, c, view, frame, w, h, agree);
  if (o.queries && framing == "far") queries(o, c, fresh, frame, e1, r, agree);
  bool ok = true;
  for (auto& [k, v] : agree.items()) ok = ok && v["ok"].get<bool>();
  r["agreement"] = agree;
  r["agree"] = ok;
  return r;
}

json run(const Options& o) {
  json out;
  const auto load_start = Clock::now();
  const Mesh mesh = load_mesh(o.mesh);
  const auto tris = to_gpu_triangles(mesh);
  const uint64_t n = tris.size();
  out["scene"] = o.mesh;
  out["triangles"] = n;
  out["load_ms"] = ms_since(load_start);
  const json cam = camera_json(o.mesh, mesh);

  auto t = Clock::now();
  EngineContext ctx(device_choice_from(""));
  out["context_ms"] = ms_since(t);
  out["pipeline_cache_warm"] = ctx.pipeline_cache_warm();
  out["device"] = ctx.device_info().name;
  t = Clock::now();
  EngineScene bvh(ctx, tris, Accel::bvh);
  out["scene_create_ms"] = ms_since(t);
  const VkpSceneStats st = bvh.stats();
  out["build_ms"] = st.build_ms;
  out["build_mtris_s"] = st.build_ms > 0 ? double(n) / st.build_ms / 1e3 : 0;
  out["bytes_per_triangle"] = st.bytes_per_triangle;
  out["device_bytes"] = st.device_bytes;
  out["nodes"] = st.nodes;

  std::unique_ptr<EngineScene> brute;
  if (o.brute_budget > 0) brute = std::make_unique<EngineScene>(ctx, tris, Accel::brute);
  std::unique_ptr<EmbreeScene> embree, embree_collect;
  if (o.embree) {
    embree = std::make_unique<EmbreeScene>(mesh, o.threads);
    out["embree_build_ms"] = embree->build_ms();
    out["embree_build_mtris_s"] = embree->build_ms() > 0 ? double(n) / embree->build_ms() / 1e3 : 0;
    out["embree_bytes_per_triangle"] = double(embree->bytes()) / double(n);
    if (o.queries) embree_collect = std::make_unique<EmbreeScene>(mesh, o.threads, true);
  }

  // Warm one-pixel pick: the centre pixel of the first size.
  {
    const gpu::View v = view_at(cam, o.sizes[0].first, o.sizes[0].second);
    const std::vector<glm::uvec2> px = {{v.size.x / 2, v.size.y / 2}};
    std::vector<gpu::Hit> h(1);
    out["pick_latency_ms"] =
        timed(5, 51, [&] { bvh.query_pixels(EngineScene::kNearest, v, px, h); });
  }

  std::vector<std::pair<std::string, json>> framings;
  for (const std::string& f : o.framings) {
    if (f == "far") {
      framings.emplace_back(f, cam);
    } else {
      int steps = 0;
      framings.emplace_back(f, close_camera(cam, bvh, o.sizes, steps));
      out["close_steps"] = steps;
    }
    out["cameras"][f] = framings.back().second;
  }
  if (!o.rays_dir.empty()) std::filesystem::create_directories(o.rays_dir);

  const Contenders contenders{tris, bvh, brute.get(), embree.get(), embree_collect.get()};
  for (const auto& [framing, fcam] : framings)
    for (const auto& [w, h] : o.sizes)
      out["runs"].push_back(run_size(o, contenders, framing, fcam, w, h));
  return out;
}

}  // namespace
}  // namespace vkpick::bench

VKPICK_BENCH_MAIN("vkpick_bench")
