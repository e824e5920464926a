// Helpers of the GPU tests: one validated Vulkan context per process, scenes framed by a
// camera, and the ray-by-ray comparison with the CPU reference.
#ifndef VKPICK_TESTS_GPU_TEST_SUPPORT_H
#define VKPICK_TESTS_GPU_TEST_SUPPORT_H

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <system_error>
#include <vector>

#include <stdlib.h>

#include "../unit/test_support.h"
#include "cast/engine_client.h"
#include "cast/reference.h"
#include "scene/camera.h"
#include "scene/mesh.h"

namespace vkpick::test {

// The context every GPU test of the process shares, made on first use. Validation is
// always on here, whatever VKPICK_VALIDATION says, so a binary run by hand is checked as
// under ctest; the device is chosen as the CLI chooses it (VKPICK_DEVICE).
inline std::unique_ptr<EngineContext>& context_slot() {
  static std::unique_ptr<EngineContext> ctx;
  return ctx;
}

inline EngineContext& context() {
  std::unique_ptr<EngineContext>& ctx = context_slot();
  if (!ctx) {
    DeviceChoice choice = device_choice_from("");
    choice.validation = true;
    ctx = std::make_unique<EngineContext>(choice);
  }
  return *ctx;
}

// Whether this run takes the discrete-GPU memory paths (VKPICK_FORCE_STAGED=1, as ctest's
// second run of the cast and BVH suites sets), read here independently of the engine.
inline bool force_staged_env() {
  const char* v = std::getenv("VKPICK_FORCE_STAGED");
  return v && *v && std::string(v) != "0";
}

// Whether frames go through the screen-tile bins whenever they can (VKPICK_TILES=always,
// as ctest's gpu.tiles.* run sets).
inline bool tiles_always_env() {
  const char* v = std::getenv("VKPICK_TILES");
  return v && std::string(v) == "always";
}

// The harness of every GPU test process (one test per process under ctest):
// - its own pipeline cache folder (XDG_CACHE_HOME), made fresh and removed at the end, so
//   no cache left by another test or run changes this one; it starts with a copy of the
//   warm Mesa shader cache that ctest's test_cache.driver leaves (the build's
//   VKPICK_TEST_DRIVER_CACHE_DIR), so llvmpipe does not compile the shader anew in every
//   process (about a second each), while vkpick's own pipeline cache still starts empty;
// - validation must really be on, and the knob VKPICK_FORCE_STAGED must reach the engine;
// - after the last test the context is destroyed and any validation message of the whole
//   process, those of device and instance destruction included, fails the run.
class GpuHarness : public ::testing::Environment {
 public:
  void SetUp() override {
    namespace fs = std::filesystem;
    std::string pattern = (fs::temp_directory_path() / "vkpick-gpu-test-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr) << "cannot make a pipeline cache folder";
    cache_ = pattern;
#ifdef VKPICK_TEST_DRIVER_CACHE_DIR
    if (const char* warm = VKPICK_TEST_DRIVER_CACHE_DIR; fs::is_directory(warm)) {
      std::error_code error;
      fs::copy(warm, fs::path(cache_) / "mesa_shader_cache_db", fs::copy_options::recursive, error);
      ASSERT_FALSE(error) << "cannot copy the warm driver cache " << warm << ": "
                          << error.message();
    }
#endif
    ASSERT_EQ(setenv("XDG_CACHE_HOME", cache_.c_str(), 1), 0);
    ASSERT_TRUE(context().validation_enabled()) << "validation was asked for but is off";
    ASSERT_EQ(context().force_staged(), force_staged_env())
        << "VKPICK_FORCE_STAGED did not reach the engine";
  }
  void TearDown() override {
    context_slot().reset();
    EXPECT_EQ(validation_messages_total(), 0u)
        << "Vulkan validation reported messages (printed above), counting those of device "
           "and instance destruction";
    std::error_code ignored;
    if (!cache_.empty()) std::filesystem::remove_all(cache_, ignored);
  }

 private:
  std::string cache_;
};

inline ::testing::Environment* const kGpuHarness =
    ::testing::AddGlobalTestEnvironment(new GpuHarness);

// Expects the memory paths the device's properties and the knob call for: staged scene
// data where device-local memory is not mappable or staging is forced, non-coherent
// mappings where forced.
inline void expect_memory_paths(const EngineScene& scene, const std::string& what) {
  const VkpSceneStats stats = scene.stats();
  const bool forced = force_staged_env();
  const bool mappable = context().device_info().device_local_mappable != 0;
  EXPECT_EQ(stats.staged != 0, forced || !mappable)
      << what << ": staged upload (forced " << forced << ", device-local memory mappable "
      << mappable << ")";
  if (forced) {
    EXPECT_NE(stats.non_coherent, 0u) << what << ": forced: non-coherent mappings";
  }
}

// Fails the current test when validation reported anything since the last call.
class ValidationCheck : public ::testing::Test {
 protected:
  void SetUp() override { before_ = context().validation_messages(); }
  void TearDown() override {
    EXPECT_EQ(context().validation_messages(), before_) << "Vulkan validation reported messages";
  }

 private:
  uint32_t before_ = 0;
};

// A static camera at `eye` looking at `at`, glFrustum-style symmetric frustum.
inline CameraSpec look_at_camera(glm::vec3 eye, glm::vec3 at, uint32_t w, uint32_t h,
                                 float near_plane, float far_plane, float half_width = 0.5f) {
  CameraSpec cam{};
  cam.o0 = cam.o1 = eye;
  cam.a0 = cam.a1 = at;
  cam.up = {0, 1, 0};
  cam.duration = 0;
  cam.is_static = true;
  cam.width = w;
  cam.height = h;
  const float half_height = half_width * float(h) / float(w);
  cam.frustum = {-half_width * near_plane,
                 half_width * near_plane,
                 -half_height * near_plane,
                 half_height * near_plane,
                 near_plane,
                 far_plane};
  return cam;
}

// A camera that sees the whole bounding box of a mesh from a slightly raised diagonal.
inline CameraSpec framing_camera(const Mesh& mesh, uint32_t w, uint32_t h) {
  const auto [lo, hi] = mesh_bounds(mesh);
  const glm::vec3 centre = 0.5f * (lo + hi);
  const float radius = 0.5f * glm::length(hi - lo);
  const glm::vec3 eye = centre + radius * glm::vec3(0.9f, 0.6f, 2.2f);
  return look_at_camera(eye, centre, w, h, 0.05f * radius, 10.0f * radius, 0.55f);
}

// Compares the engine's hits with the reference ray by ray: same triangle, t within
// 1e-5 relative, barycentrics within 1e-5. Returns the number of hits (so callers can
// assert the scene was actually seen).
inline size_t expect_same_hits(const std::vector<gpu::Hit>& gpu_hits,
                               const std::vector<gpu::Hit>& ref_hits, const std::string& what) {
  EXPECT_EQ(gpu_hits.size(), ref_hits.size());
  size_t hits = 0, failures = 0;
  for (size_t i = 0; i < gpu_hits.size() && i < ref_hits.size(); ++i) {
    const gpu::Hit& g = gpu_hits[i];
    const gpu::Hit& r = ref_hits[i];
    bool ok = g.prim == r.prim;
    if (r.prim >= 0) {
      ++hits;
      ok = ok && std::abs(g.t - r.t) <= 1e-5f * std::abs(r.t) && std::abs(g.a - r.a) <= 1e-5f &&
           std::abs(g.b - r.b) <= 1e-5f;
    } else {
      ok = ok && std::isinf(g.t) && g.t > 0 && g.a == 0 && g.b == 0;
    }
    if (!ok && ++failures <= 10) {
      ADD_FAILURE() << what << ": ray " << i << ": gpu (t " << g.t << ", prim " << g.prim << ", a "
                    << g.a << ", b " << g.b << ") vs reference (t " << r.t << ", prim " << r.prim
                    << ", a " << r.a << ", b " << r.b << ")";
    }
  }
  EXPECT_EQ(failures, 0u) << what;
  return hits;
}

// Random triangles of many shapes: general, coincident pairs, overlapping, slivers,
// axis-aligned in each plane, zero-area, at scales from 1e-3 to 1e3.
inline Mesh random_soup(uint32_t seed, size_t count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  Mesh mesh;
  mesh.object_names = {"default"};
  auto add = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c) {
    const uint32_t base = uint32_t(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), {a, b, c});
    mesh.triangles.push_back({base, base + 1, base + 2});
    mesh.triangle_object.push_back(0);
  };
  auto point = [&] { return glm::vec3(unit(rng), unit(rng), unit(rng)); };
  while (mesh.triangles.size() < count) {
    const float scale = std::pow(10.0f, float(int(rng() % 3)) - 1.0f);
    const glm::vec3 c = point();
    const glm::vec3 a = c + 0.3f * scale * point(), b = c + 0.3f * scale * point(),
                    d = c + 0.3f * scale * point();
    switch (rng() % 6) {
      case 0: add(a, b, d); break;
      case 1:
        add(a, b, d);
        add(a, b, d);
        break;  // coincident
      case 2:
        add(a, b, d);
        add(a + 0.01f * point(), b, d);
        break;                                                                 // overlapping
      case 3: add(a, b, a + 1e-4f * (b - a) + glm::vec3(0, 1e-5f, 0)); break;  // sliver
      case 4: {  // axis-aligned: constant x, y or z
        const int axis = int(rng() % 3);
        glm::vec3 p = a, q = b, r = d;
        q[axis] = p[axis];
        r[axis] = p[axis];
        add(p, q, r);
        break;
      }
      default: add(a, b, a + 0.5f * (b - a)); break;  // collinear: zero area
    }
  }
  return mesh;
}

// A random soup scaled by `scale` about the origin, and a camera at the same scale: from
// scale * (0.3, 0.2, 3) towards the origin, near 0.5 scale, far 10 scale.
inline BuiltinScene scaled_soup(uint32_t seed, size_t count, float scale, uint32_t w, uint32_t h) {
  Mesh mesh = random_soup(seed, count);
  for (auto& v : mesh.vertices) v *= scale;
  return {std::move(mesh), look_at_camera(scale * glm::vec3(0.3f, 0.2f, 3.0f), {0, 0, 0}, w, h,
                                          0.5f * scale, 10.0f * scale, 0.4f)};
}

// The shared test meshes beside the checkout, or empty when they are absent (found as the
// unit tests find them).
inline std::filesystem::path shared_meshes() {
  return shared_meshes_dir();
}

// Every .obj file of the shared test meshes, sorted; empty when they are absent.
inline std::vector<std::filesystem::path> shared_obj_files() {
  std::vector<std::filesystem::path> files;
  const auto dir = shared_meshes();
  if (dir.empty()) return files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".obj") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace vkpick::test

#endif  // VKPICK_TESTS_GPU_TEST_SUPPORT_H
