// Helpers shared by the unit tests: where the real meshes are, temporary files,
// vector comparisons and a triangle facing the camera.
#ifndef VKPICK_TESTS_UNIT_TEST_SUPPORT_H
#define VKPICK_TESTS_UNIT_TEST_SUPPORT_H

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "load/builtin_scenes.h"
#include "scene/camera.h"
#include "shared/types.h"

namespace vkpick::test {

// One triangle facing the camera, covering the middle of the view.
inline std::vector<gpu::Triangle> facing_triangle() {
  gpu::Triangle t{};
  t.v0 = {-1, -1, 0, 1};  // w = 1: hittable
  t.v1 = {1, -1, 0, 0};
  t.v2 = {0, 1, 0, 0};
  return {t};
}

// The shared test meshes live beside the checkout (../shared/meshes); the build passes
// VKPICK_SHARED_MESHES to override that. Empty when neither folder exists.
inline std::filesystem::path shared_meshes_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("VKPICK_SHARED_MESHES"); env && *env && fs::is_directory(env))
    return fs::path(env);
  // This file is <checkout>/tests/unit/test_support.h.
  // Canonical first: included from tests/gpu/ as "../unit/test_support.h", __FILE__ holds "..".
  const fs::path checkout =
      fs::weakly_canonical(fs::path(__FILE__)).parent_path().parent_path().parent_path();
  const fs::path dir = checkout.parent_path() / "shared" / "meshes";
  return fs::is_directory(dir) ? dir : fs::path();
}

// The path of a shared mesh, or an empty path (the caller skips) when it is not there.
inline std::filesystem::path shared_mesh(const std::string& file) {
  const std::filesystem::path dir = shared_meshes_dir();
  if (dir.empty() || !std::filesystem::is_regular_file(dir / file)) return {};
  return dir / file;
}

// Whether this is CI (CI=true), where ../shared is always there: a test that would skip
// for want of it is broken there, so it fails instead.
inline bool in_ci() {
  const char* ci = std::getenv("CI");
  return ci && std::string(ci) == "true";
}

// GTEST_SKIP() outside CI, a fatal failure in CI; streams the reason like GTEST_SKIP():
// VKPICK_SKIP() << why. (gtest's own GTEST_SKIP_ with the result type chosen at run time.)
#define VKPICK_SKIP()                                                                     \
  GTEST_AMBIGUOUS_ELSE_BLOCKER_                                                           \
  return GTEST_MESSAGE_(                                                                  \
      ::vkpick::test::in_ci() ? "CI=true (../shared is there): a skip fails" : "Skipped", \
      ::vkpick::test::in_ci() ? ::testing::TestPartResult::kFatalFailure                  \
                              : ::testing::TestPartResult::kSkip)

#define VKPICK_REQUIRE_MESH(var, file)                                 \
  const std::filesystem::path var = ::vkpick::test::shared_mesh(file); \
  if (var.empty())                                                     \
  VKPICK_SKIP() << "shared mesh " file                                 \
                   " not found (../shared/meshes next "                \
                   "to the checkout, or VKPICK_SHARED_MESHES)"

// A builtin scene with its own camera at a smaller viewport (fewer pixels, same view).
inline BuiltinScene builtin_at(const std::string& name, uint32_t w, uint32_t h) {
  BuiltinScene scene = make_builtin(name);
  scene.camera.width = w;
  scene.camera.height = h;
  return scene;
}

// A w x h camera of 60 degrees (near 0.1, far 100) placed by `placement`: eye and at, or
// an animation's o0, o1, a0, a1 and duration.
inline CameraSpec small_camera_at(nlohmann::json placement, int w, int h) {
  placement["width"] = w;
  placement["height"] = h;
  placement["fovy_deg"] = 60;
  placement["near"] = 0.1;
  placement["far"] = 100;
  return parse_camera(placement, "test");
}

// The scene's camera at time 0, as the casters receive it.
inline gpu::View view_at_start(const CameraSpec& camera) {
  return make_gpu_view(view_frame_at(camera, 0.0), camera);
}

// Whether two hit arrays are the same bytes (t, prim, a, b of every ray).
inline bool same_bytes(const std::vector<gpu::Hit>& a, const std::vector<gpu::Hit>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(gpu::Hit)) == 0;
}

// The mesh's triangles are exactly `want` (vertex indices), in order.
inline void expect_triangles(const Mesh& m, const std::vector<glm::uvec3>& want) {
  ASSERT_EQ(m.triangles.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i)
    EXPECT_EQ(m.triangles[i], want[i]) << "triangle " << i;
}

// The same hits, ray by ray: the same triangle at the same distance.
inline void expect_same_hits(const std::vector<gpu::Hit>& got, const std::vector<gpu::Hit>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].prim, want[i].prim) << i;
    EXPECT_EQ(got[i].t, want[i].t) << i;
  }
}

// A file in a fresh temporary folder, removed with the object.
class TempFile {
 public:
  TempFile(const std::string& name, const std::string& content) {
    dir_ = std::filesystem::temp_directory_path() /
           ("vkpick-unit-" + std::to_string(::getpid()) + "-" + std::to_string(counter()++));
    std::filesystem::create_directories(dir_);
    path_ = dir_ / name;
    std::ofstream(path_, std::ios::binary) << content;
  }
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  std::string path() const { return path_.string(); }
  std::string dir() const { return dir_.string(); }

 private:
  static int& counter() {
    static int n = 0;
    return n;
  }
  std::filesystem::path dir_, path_;
};

inline ::testing::AssertionResult vec3_near(const glm::vec3& got, const glm::vec3& want,
                                            float tol) {
  for (int i = 0; i < 3; ++i)
    if (!(std::abs(got[i] - want[i]) <= tol))
      return ::testing::AssertionFailure()
             << "got (" << got.x << ", " << got.y << ", " << got.z << "), want (" << want.x << ", "
             << want.y << ", " << want.z << "), component " << i << " off by "
             << std::abs(got[i] - want[i]) << " > " << tol;
  return ::testing::AssertionSuccess();
}

#define EXPECT_VEC3_NEAR(got, want, tol) \
  EXPECT_TRUE(::vkpick::test::vec3_near((got), (want), (tol)))

// Runs f, expects it to throw E, and returns the message (for substring checks).
template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw the wrong exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "did not throw";
  return {};
}

}  // namespace vkpick::test

#endif  // VKPICK_TESTS_UNIT_TEST_SUPPORT_H
