// Helpers of the GPU tests: one validated Vulkan context per process, scenes framed by a
// camera, and the ray-by-ray comparison with the CPU reference.
#ifndef VKPICK_TESTS_GPU_TEST_SUPPORT_H
#define VKPICK_TESTS_GPU_TEST_SUPPORT_H

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "camera.h"
#include "engine_client.h"
#include "mesh.h"
#include "reference.h"

namespace vkpick::test {

// The context every GPU test shares; validation is on (VKPICK_VALIDATION=1 under ctest).
inline EngineContext& context() {
  static EngineContext* ctx = [] {
    DeviceChoice choice = device_choice_from("");
    return new EngineContext(choice);
  }();
  return *ctx;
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
  cam.frustum = {-half_width * near_plane, half_width * near_plane, -half_height * near_plane,
                 half_height * near_plane, near_plane, far_plane};
  return cam;
}

// A camera that sees the whole bounding box of a mesh from a slightly raised diagonal.
inline CameraSpec framing_camera(const Mesh& mesh, uint32_t w, uint32_t h) {
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const auto& v : mesh.vertices) {
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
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
      ADD_FAILURE() << what << ": ray " << i << ": gpu (t " << g.t << ", prim " << g.prim
                    << ", a " << g.a << ", b " << g.b << ") vs reference (t " << r.t
                    << ", prim " << r.prim << ", a " << r.a << ", b " << r.b << ")";
    }
  }
  EXPECT_EQ(failures, 0u) << what;
  return hits;
}

// The shared test meshes beside the checkout, or empty when they are absent.
inline std::filesystem::path shared_meshes() {
  const char* env = std::getenv("VKPICK_SHARED_MESHES");
  if (env && std::filesystem::is_directory(env)) return env;
  return {};
}

}  // namespace vkpick::test

#endif  // VKPICK_TESTS_GPU_TEST_SUPPORT_H
