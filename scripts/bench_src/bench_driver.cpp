// scripts/bench's driver: one scene, every contender on the same primary rays in this one
// process, figures as one JSON object on stdout. scripts/bench runs it per scene, prints
// the table and writes bench.json.
//
//   vkpick_bench --mesh SPEC [--size WxH ...] [--frames N] [--warmup N] [--threads N]
//                [--brute-budget TESTS] [--reference-budget TESTS] [--no-embree]
//                [--no-queries]
//
// Contenders: vkpick's Vulkan BVH path (whole frames, cast_frame), its brute-force path
// and the CPU reference (both brute force, so on an even sample of the frame's pixels
// sized to about TESTS ray-triangle tests), Embree 3 rtcIntersect1 and coherent
// rtcIntersect8 (whole frames, same rays and clip). Then the queries beyond the nearest
// hit on the same frames: occlusion (vkpick QUERY_ANY against rtcOccluded1) and the
// first 4 hits (QUERY_HITS with 4 slots against rtcIntersect1 with a collecting
// intersection filter). Times are medians of --frames runs after --warmup runs.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agreement.h"
#include "core/builtin_scenes.h"
#include "core/camera.h"
#include "embree_caster.h"
#include "core/engine_client.h"
#include "core/mesh.h"
#include "core/reference.h"

namespace vkpick::bench {
namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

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
  bool embree = true, queries = true;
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
    if (a == "--mesh") o.mesh = value();
    else if (a == "--size") {
      const std::string v = value();
      const auto x = v.find('x');
      if (x == std::string::npos) throw std::invalid_argument("--size takes WxH");
      o.sizes.emplace_back(std::stoul(v.substr(0, x)), std::stoul(v.substr(x + 1)));
    } else if (a == "--frames") o.frames = std::stoi(value());
    else if (a == "--warmup") o.warmup = std::stoi(value());
    else if (a == "--threads") o.threads = unsigned(std::stoul(value()));
    else if (a == "--brute-budget") o.brute_budget = std::stod(value());
    else if (a == "--reference-budget") o.reference_budget = std::stod(value());
    else if (a == "--no-embree") o.embree = false;
    else if (a == "--no-queries") o.queries = false;
    else throw std::invalid_argument("unknown argument " + a);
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
  return {{"eye", {eye.x, eye.y, eye.z}}, {"at", {c.x, c.y, c.z}}, {"fovy_deg", 40.0},
          {"near", 0.01 * dist}, {"far", dist + 2 * r}, {"width", 1}, {"height", 1}};
}

gpu::View view_at(json cam, uint32_t w, uint32_t h) {
  cam["width"] = w;
  cam["height"] = h;
  const CameraSpec spec = parse_camera(cam, "bench camera");
  return make_gpu_view(view_frame_at(spec, 0.0), spec);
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

double mrays(uint64_t rays, double ms) { return ms > 0 ? double(rays) / ms / 1e3 : 0; }

uint64_t bit_mismatches(const std::vector<gpu::Hit>& frame, const std::vector<gpu::Hit>& hits,
                        const std::vector<uint32_t>& idx) {
  uint64_t n = 0;
  for (size_t i = 0; i < idx.size(); ++i)
    n += std::memcmp(&frame[idx[i]], &hits[i], sizeof(gpu::Hit)) != 0;
  return n;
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
    out["embree_bytes_per_triangle"] = double(embree->bytes()) / double(n);
    if (o.queries) embree_collect = std::make_unique<EmbreeScene>(mesh, o.threads, true);
  }

  // Warm one-pixel pick: the centre pixel of the first size.
  {
    const gpu::View v = view_at(cam, o.sizes[0].first, o.sizes[0].second);
    const std::vector<glm::uvec2> px = {{v.size.x / 2, v.size.y / 2}};
    std::vector<gpu::Hit> h(1);
    out["pick_latency_ms"] = timed(5, 51, [&] { bvh.cast_pixels(v, px, h); });
  }

  for (const auto& [w, h] : o.sizes) {
    json r;
    const gpu::View view = view_at(cam, w, h);
    const uint64_t pixels = uint64_t(w) * h;
    r["width"] = w;
    r["height"] = h;
    std::vector<gpu::Hit> frame(pixels);
    const double vk_ms = timed(o.warmup, o.frames, [&] { bvh.cast_frame(view, 0, frame); });
    r["vk_bvh_ms"] = vk_ms;
    r["vk_bvh_mrays"] = mrays(pixels, vk_ms);
    r["hit_fraction"] =
        double(std::count_if(frame.begin(), frame.end(), [](auto& x) { return x.prim >= 0; })) /
        double(pixels);
    r["retried_rays"] = bvh.stats().retried_rays;
    json agree;

    if (brute) {
      const auto idx = sample(pixels, uint64_t(o.brute_budget / double(n)));
      const auto xy = as_xy(idx, w);
      std::vector<gpu::Hit> hits(xy.size());
      std::vector<glm::uvec2> warm(xy.begin(), xy.begin() + std::min<size_t>(xy.size(), 64));
      std::vector<gpu::Hit> warm_hits(warm.size());
      brute->cast_pixels(view, warm, warm_hits);
      const double ms = timed(0, 1, [&] { brute->cast_pixels(view, xy, hits); });
      r["vk_brute_rays"] = xy.size();
      r["vk_brute_mrays"] = mrays(xy.size(), ms);
      agree["vk_brute"] = compare_hits(view, tris, frame, hits, idx).to_json();
      agree["vk_brute"]["bit_mismatches"] = bit_mismatches(frame, hits, idx);
      agree["vk_brute"]["ok"] = bit_mismatches(frame, hits, idx) == 0;
    }
    if (o.reference_budget > 0) {
      const auto idx = sample(pixels, uint64_t(o.reference_budget / double(n)));
      const auto xy = as_xy(idx, w);
      std::vector<gpu::Hit> hits(xy.size());
      const double ms =
          timed(0, 1, [&] { reference_cast_pixels(tris, view, xy, hits, o.threads); });
      r["cpu_reference_rays"] = xy.size();
      r["cpu_reference_mrays"] = mrays(xy.size(), ms);
      agree["cpu_reference"] = compare_hits(view, tris, frame, hits, idx).to_json();
    }
    std::vector<gpu::Hit> e1, e8;
    if (embree) {
      const double ms1 = timed(o.warmup, o.frames, [&] { embree->cast_frame(view, false, e1); });
      const double ms8 = timed(o.warmup, o.frames, [&] { embree->cast_frame(view, true, e8); });
      r["embree1_mrays"] = mrays(pixels, ms1);
      r["embree8_mrays"] = mrays(pixels, ms8);
      r["ratio_vs_embree1"] = ms1 > 0 ? ms1 / vk_ms : 0;
      r["ratio_vs_embree8"] = ms8 > 0 ? ms8 / vk_ms : 0;
      agree["embree1"] = compare_hits(view, tris, frame, e1).to_json();
      agree["embree8"] = compare_hits(view, tris, frame, e8).to_json();
    }
    if (o.queries) {
      // Occlusion: one slot a pixel, a hit (prim >= 0) where anything is in the interval.
      std::vector<gpu::Hit> any(pixels);
      const VkpQuery any_query{gpu::QUERY_ANY, 1};
      const double any_ms =
          timed(o.warmup, o.frames, [&] { bvh.query_frame(any_query, view, 0, any); });
      r["vk_any_mrays"] = mrays(pixels, any_ms);
      std::vector<uint8_t> vk_occluded(pixels);
      for (uint64_t i = 0; i < pixels; ++i) vk_occluded[i] = any[i].prim >= 0;
      // The same triangle test decides both: occluded exactly where the nearest hit is.
      {
        Agreement self;
        for (uint64_t i = 0; i < pixels; ++i) {
          ++self.rays;
          if (bool(vk_occluded[i]) == (frame[i].prim >= 0)) ++self.same;
          else ++self.bad;
        }
        agree["vk_any_vs_nearest"] = self.to_json();
      }
      // The first kHits hits, kHits slots a pixel.
      std::vector<gpu::Hit> list(pixels * kHits);
      const VkpQuery hits_query{gpu::QUERY_HITS, kHits};
      const double hits_ms =
          timed(o.warmup, o.frames, [&] { bvh.query_frame(hits_query, view, 0, list); });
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
          if (std::memcmp(&list[i * kHits], &frame[i], sizeof(gpu::Hit)) == 0) ++first.same;
          else ++first.bad;
        }
        agree["vk_hits_first_vs_nearest"] = first.to_json();
      }
      if (embree) {
        std::vector<uint8_t> e_occluded;
        const double occ_ms =
            timed(o.warmup, o.frames, [&] { embree->occluded_frame(view, e_occluded); });
        r["embree_occluded1_mrays"] = mrays(pixels, occ_ms);
        r["ratio_any_vs_embree"] = occ_ms > 0 ? occ_ms / any_ms : 0;
        agree["embree_occluded1"] =
            compare_occlusion(view, tris, frame, e1, vk_occluded, e_occluded).to_json();
        std::vector<gpu::Hit> e_list;
        const double ek_ms = timed(o.warmup, o.frames,
                                   [&] { embree_collect->hits_frame(view, kHits, e_list); });
        r["embree_hits_mrays"] = mrays(pixels, ek_ms);
        r["ratio_hits_vs_embree"] = ek_ms > 0 ? ek_ms / hits_ms : 0;
        agree["embree_hits"] = compare_hit_lists(view, tris, kHits, list, e_list).to_json();
      }
    }
    bool ok = true;
    for (auto& [k, v] : agree.items()) ok = ok && v["ok"].get<bool>();
    r["agreement"] = agree;
    r["agree"] = ok;
    out["runs"].push_back(r);
  }
  return out;
}

}  // namespace
}  // namespace vkpick::bench

int main(int argc, char** argv) {
  try {
    const auto o = vkpick::bench::parse(argc, argv);
    std::cout << vkpick::bench::run(o).dump() << "\n";
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "vkpick_bench: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "vkpick_bench: error: " << e.what() << "\n";
    return 1;
  }
}
