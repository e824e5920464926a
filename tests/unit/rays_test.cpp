// Pixel rays (shared/raytrace.h pixel_ray) through views built by the camera code, for
// asymmetric frusta, against directions worked out by hand:
//   xn = l + (r - l)(xp + 0.5)/w, yn = t - (t - b)(yp + 0.5)/h, d ~ xn x + yn y - n z.
#include <gtest/gtest.h>

#include <cmath>

#include "scene/camera.h"
#include "shared/raytrace.h"
#include "test_support.h"

namespace vkpick {
namespace {

gpu::View view_of(nlohmann::json eye, nlohmann::json at, double l, double r, double b, double t,
                  double n, int w, int h) {
  nlohmann::json j = {{"eye", eye},
                      {"at", at},
                      {"width", w},
                      {"height", h},
                      {"frustum", {{"l", l}, {"r", r}, {"b", b}, {"t", t}, {"n", n}, {"f", 100}}}};
  CameraSpec c = parse_camera(j, "test");
  return make_gpu_view(view_frame_at(c, 0), c);
}

struct Ray {
  glm::vec3 o, d;
  float depth_scale;
};

Ray ray(const gpu::View& v, unsigned x, unsigned y) {
  Ray r;
  gpu::pixel_ray(v, x, y, r.o, r.d, r.depth_scale);
  return r;
}

void expect_dir(const Ray& r, glm::vec3 unnormalised, glm::vec3 origin, float n) {
  const float len = std::sqrt(glm::dot(unnormalised, unnormalised));
  EXPECT_VEC3_NEAR(r.d, unnormalised / len, 1e-6f);
  EXPECT_NEAR(glm::length(r.d), 1.0f, 1e-6f);
  EXPECT_EQ(r.o, origin);
  // depth_scale = dot(d, -z) = n / |xn x + yn y - n z|.
  EXPECT_NEAR(r.depth_scale, n / len, 1e-6f);
}

// Camera at the origin looking down -z (x, y, z are the world axes); frustum l=-1, r=3,
// b=-1, t=2 at n=1; 4 x 3 pixels, so each pixel is 1 x 1 on the near plane.
TEST(PixelRays, AsymmetricFrustumCorners) {
  const gpu::View v = view_of({0, 0, 0}, {0, 0, -1}, -1, 3, -1, 2, 1, 4, 3);
  expect_dir(ray(v, 0, 0), {-0.5f, 1.5f, -1}, {0, 0, 0}, 1);   // top-left
  expect_dir(ray(v, 3, 0), {2.5f, 1.5f, -1}, {0, 0, 0}, 1);    // top-right
  expect_dir(ray(v, 0, 2), {-0.5f, -0.5f, -1}, {0, 0, 0}, 1);  // bottom-left
  expect_dir(ray(v, 3, 2), {2.5f, -0.5f, -1}, {0, 0, 0}, 1);   // bottom-right
  expect_dir(ray(v, 1, 1), {0.5f, 0.5f, -1}, {0, 0, 0}, 1);
}

TEST(PixelRays, AsymmetricFrustumCentre) {
  // 5 x 3 pixels over l=-1, r=4, b=-1, t=2: the centre pixel (2, 1) sees (1.5, 0.5).
  const gpu::View v = view_of({0, 0, 0}, {0, 0, -1}, -1, 4, -1, 2, 1, 5, 3);
  expect_dir(ray(v, 2, 1), {1.5f, 0.5f, -1}, {0, 0, 0}, 1);
  // A symmetric frustum with an odd size looks straight ahead at its centre.
  const gpu::View s = view_of({0, 0, 0}, {0, 0, -1}, -2, 2, -1, 1, 0.5, 5, 3);
  const Ray c = ray(s, 2, 1);
  EXPECT_EQ(c.d, glm::vec3(0, 0, -1));
  EXPECT_EQ(c.depth_scale, 1.0f);
}

TEST(PixelRays, RotatedCameraAndNearPlane) {
  // Eye (3,0,0) looking at the origin: x = (0,0,-1), y = (0,1,0), z = (1,0,0), so
  // d ~ xn x + yn y - n z = (-n, yn, -xn). n = 2, l=-1, r=3, b=-2, t=1, 2 x 2 pixels.
  const gpu::View v = view_of({3, 0, 0}, {0, 0, 0}, -1, 3, -2, 1, 2, 2, 2);
  // (0,0): xn = -1 + 4(0.25) = 0, yn = 1 - 3(0.25) = 0.25.
  expect_dir(ray(v, 0, 0), {-2, 0.25f, 0}, {3, 0, 0}, 2);
  // (1,1): xn = -1 + 4(0.75) = 2, yn = 1 - 3(0.75) = -1.25.
  expect_dir(ray(v, 1, 1), {-2, -1.25f, -2}, {3, 0, 0}, 2);
  // (1,0): xn = 2, yn = 0.25.
  expect_dir(ray(v, 1, 0), {-2, 0.25f, -2}, {3, 0, 0}, 2);
}

TEST(PixelRays, TopLeftIsRowZero) {
  // Rows go down the image: pixel (0, 0) looks up (+y), the last row down.
  const gpu::View v = view_of({0, 0, 0}, {0, 0, -1}, -1, 1, -1, 1, 1, 2, 2);
  EXPECT_GT(ray(v, 0, 0).d.y, 0);
  EXPECT_LT(ray(v, 0, 0).d.x, 0);
  EXPECT_LT(ray(v, 0, 1).d.y, 0);
  EXPECT_GT(ray(v, 1, 1).d.x, 0);
}

}  // namespace
}  // namespace vkpick
