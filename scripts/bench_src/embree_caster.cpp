#include "embree_caster.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

#include "shared/raytrace.h"

namespace vkpick::bench {
namespace {

std::atomic<int64_t> g_bytes{0};

bool count_bytes(void*, ssize_t bytes, bool) {
  g_bytes += bytes;
  return true;
}

// The primary ray of pixel (x, y) exactly as the shader makes it, with the conventions'
// eye-depth clip n <= t dot(d, -z) <= f turned into a ray-parameter range.
void pixel_ray(const gpu::View& v, uint32_t x, uint32_t y, glm::vec3& o, glm::vec3& d, float& tnear,
               float& tfar) {
  float depth_scale;
  gpu::pixel_ray(v, x, y, o, d, depth_scale);
  tnear = v.depth.x / depth_scale;
  tfar = v.depth.y / depth_scale;
}

// That ray as Embree's single-ray hit record, with no hit yet.
RTCRayHit pixel_ray_hit(const gpu::View& v, uint32_t x, uint32_t y) {
  glm::vec3 o, d;
  float tn, tf;
  pixel_ray(v, x, y, o, d, tn, tf);
  RTCRayHit rh{};
  rh.ray = {o.x, o.y, o.z, tn, d.x, d.y, d.z, 0.0f, tf, 0xffffffffu, 0, 0};
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

gpu::Hit to_hit(float tfar, unsigned prim, float u, float v) {
  if (prim == RTC_INVALID_GEOMETRY_ID) return gpu::Hit{INFINITY, -1, 0.0f, 0.0f};
  return gpu::Hit{tfar, int32_t(prim), u, v};
}

// What the collecting filter sees of one rtcIntersect1 call: Embree hands the filter the
// context it was given, so the ray's list travels behind the context.
struct CollectContext {
  RTCIntersectContext base;  // first, so that &base is the CollectContext
  gpu::Hit* list;            // k slots, sorted by (t, prim); count of them used
  uint32_t k, count;
};

bool before(const gpu::Hit& a, const gpu::Hit& b) {
  return a.t < b.t || (a.t == b.t && a.prim < b.prim);
}

void collect(const RTCFilterFunctionNArguments* args) {
  auto* c = reinterpret_cast<CollectContext*>(args->context);
  // rtcIntersect1: N is 1.
  const gpu::Hit h{RTCRayN_tfar(args->ray, args->N, 0),
                   int32_t(RTCHitN_primID(args->hit, args->N, 0)), RTCHitN_u(args->hit, args->N, 0),
                   RTCHitN_v(args->hit, args->N, 0)};
  const bool known =
      std::any_of(c->list, c->list + c->count, [&](const gpu::Hit& o) { return o.prim == h.prim; });
  if (!known && (c->count < c->k || before(h, c->list[c->k - 1]))) {
    uint32_t i = std::min(c->count, c->k - 1);
    for (; i > 0 && before(h, c->list[i - 1]); --i) c->list[i] = c->list[i - 1];
    c->list[i] = h;
    c->count = std::min(c->count + 1, c->k);
  }
  if (c->count < c->k) {
    args->valid[0] = 0;  // rejected: Embree restores tfar and goes on
  } else {
    // Accepted, with tfar the k-th hit's (Embree keeps a filter's tfar, and compares
    // with <=, so a hit at that very t still comes).
    RTCRayN_tfar(args->ray, args->N, 0) = c->list[c->k - 1].t;
  }
}

}  // namespace

EmbreeScene::EmbreeScene(const Mesh& mesh, unsigned threads, bool collect_hits)
    : threads_(threads), collect_(collect_hits) {
  const std::string config = "threads=" + std::to_string(threads);
  device_ = rtcNewDevice(config.c_str());
  if (!device_) throw std::runtime_error("rtcNewDevice failed");
  rtcSetDeviceMemoryMonitorFunction(device_, count_bytes, nullptr);
  const auto start = std::chrono::steady_clock::now();
  const int64_t before = g_bytes.load();
  scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = mesh.vertices[i][k];
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                            RTC_FORMAT_UINT3, 3 * sizeof(uint32_t),
                                                            mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = mesh.triangles[i][k];
  if (collect_) rtcSetGeometryIntersectFilterFunction(geom, collect);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene_);
  build_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  bytes_ = g_bytes.load() - before;
  if (rtcGetDeviceError(device_) != RTC_ERROR_NONE)
    throw std::runtime_error("Embree failed to build the scene");
}

EmbreeScene::~EmbreeScene() {
  rtcReleaseScene(scene_);
  rtcReleaseDevice(device_);
}

void EmbreeScene::rows(const gpu::View& view, bool packet8, uint32_t y0, uint32_t y1,
                       std::vector<gpu::Hit>& hits) const {
  const uint32_t w = view.size.x;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  if (!packet8) {
    for (uint32_t y = y0; y < y1; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        RTCRayHit rh = pixel_ray_hit(view, x, y);
        rtcIntersect1(scene_, &ctx, &rh);
        hits[size_t(y) * w + x] = to_hit(rh.ray.tfar, rh.hit.primID, rh.hit.u, rh.hit.v);
      }
    return;
  }
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  // Packets of 4x2 pixels; y0 is even (see cast_frame).
  for (uint32_t y = y0; y < y1; y += 2)
    for (uint32_t x = 0; x < w; x += 4) {
      alignas(32) RTCRayHit8 rh;
      alignas(32) int valid[8];
      uint32_t px[8], py[8];
      for (int i = 0; i < 8; ++i) {
        px[i] = x + (i & 3);
        py[i] = y + (i >> 2);
        valid[i] = (px[i] < w && py[i] < y1) ? -1 : 0;
        glm::vec3 o(0), d(0, 0, 1);
        float tn = 0, tf = 0;
        if (valid[i]) pixel_ray(view, px[i], py[i], o, d, tn, tf);
        rh.ray.org_x[i] = o.x;
        rh.ray.org_y[i] = o.y;
        rh.ray.org_z[i] = o.z;
        rh.ray.tnear[i] = tn;
        rh.ray.dir_x[i] = d.x;
        rh.ray.dir_y[i] = d.y;
        rh.ray.dir_z[i] = d.z;
        rh.ray.time[i] = 0;
        rh.ray.tfar[i] = tf;
        rh.ray.mask[i] = 0xffffffffu;
        rh.ray.id[i] = 0;
        rh.ray.flags[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect8(valid, scene_, &ctx, &rh);
      for (int i = 0; i < 8; ++i)
        if (valid[i])
          hits[size_t(py[i]) * w + px[i]] =
              to_hit(rh.ray.tfar[i], rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i]);
    }
}

void EmbreeScene::bands(uint32_t h, const std::function<void(uint32_t, uint32_t)>& band) const {
  // Bands of 16 rows handed out dynamically, so both threads finish together.
  constexpr uint32_t kBand = 16;
  std::atomic<uint32_t> next{0};
  auto work = [&] {
    for (uint32_t y; (y = next.fetch_add(kBand)) < h;) band(y, std::min(h, y + kBand));
  };
  std::vector<std::thread> pool;
  for (unsigned i = 1; i < threads_; ++i) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

void EmbreeScene::cast_frame(const gpu::View& view, bool packet8,
                             std::vector<gpu::Hit>& hits) const {
  hits.assign(size_t(view.size.x) * view.size.y, gpu::Hit{});
  bands(view.size.y, [&](uint32_t y0, uint32_t y1) { rows(view, packet8, y0, y1, hits); });
}

void EmbreeScene::cast_rays(std::span<const gpu::Ray> rays, std::vector<gpu::Hit>& hits) const {
  hits.assign(rays.size(), gpu::Hit{});
  // bands() hands out 16 "rows" at a time: a row here is kChunk consecutive rays.
  constexpr size_t kChunk = 256;
  const size_t n = rays.size();
  bands(uint32_t((n + kChunk - 1) / kChunk), [&](uint32_t c0, uint32_t c1) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t i = c0 * kChunk, end = std::min(n, c1 * kChunk); i < end; ++i) {
      const gpu::Ray& r = rays[i];
      RTCRayHit rh{};
      rh.ray = {r.origin.x,
                r.origin.y,
                r.origin.z,
                r.origin.w,
                r.direction.x,
                r.direction.y,
                r.direction.z,
                0.0f,
                r.direction.w,
                0xffffffffu,
                0,
                0};
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene_, &ctx, &rh);
      hits[i] = to_hit(rh.ray.tfar, rh.hit.primID, rh.hit.u, rh.hit.v);
    }
  });
}

void EmbreeScene::occluded_frame(const gpu::View& view, std::vector<uint8_t>& occluded) const {
  const uint32_t w = view.size.x;
  occluded.assign(size_t(w) * view.size.y, 0);
  bands(view.size.y, [&](uint32_t y0, uint32_t y1) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (uint32_t y = y0; y < y1; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        RTCRay ray = pixel_ray_hit(view, x, y).ray;
        rtcOccluded1(scene_, &ctx, &ray);
        // rtcOccluded1 sets tfar to -inf where it found something.
        occluded[size_t(y) * w + x] = ray.tfar < 0 ? 1 : 0;
      }
  });
}

void EmbreeScene::hits_frame(const gpu::View& view, uint32_t k, std::vector<gpu::Hit>& hits) const {
  if (!collect_) throw std::logic_error("hits_frame needs an EmbreeScene made with collect");
  if (k == 0) throw std::invalid_argument("hits_frame: k must be at least 1");
  const uint32_t w = view.size.x;
  hits.assign(size_t(w) * view.size.y * k, gpu::Hit{INFINITY, -1, 0.0f, 0.0f});
  bands(view.size.y, [&](uint32_t y0, uint32_t y1) {
    CollectContext ctx;
    rtcInitIntersectContext(&ctx.base);
    ctx.k = k;
    for (uint32_t y = y0; y < y1; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        RTCRayHit rh = pixel_ray_hit(view, x, y);
        ctx.list = hits.data() + (size_t(y) * w + x) * k;
        ctx.count = 0;
        rtcIntersect1(scene_, &ctx.base, &rh);
      }
  });
}

}  // namespace vkpick::bench
