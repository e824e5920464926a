// The scene origin (scene/mesh.h, docs/conventions.md "Scene origin"): the automatic rule
// on hand-computed boxes, --origin's values, and the placing of double positions.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "base/errors.h"
#include "load/mesh_readers.h"
#include "scene/mesh.h"
#include "test_support.h"

namespace vkpick {
namespace {

using test::error_of;

TEST(AutoOrigin, HandComputedBoxes) {
  // Near the origin: (0, 0, 0) (side 0.2: g = 2^(-2 + 6) = 16).
  EXPECT_EQ(auto_origin({-0.1, 0.0, -0.1}, {0.1, 0.2, 0.1}), glm::dvec3(0.0));
  // The UTM bunny: side 1.5, g = 2^(1 + 6) = 128; 512345 / 128 = 4002.7 -> 4003 * 128,
  // 4012345 / 128 = 31346.4 -> 31346 * 128; z within 64 of 0.
  EXPECT_EQ(auto_origin({512344.25, 4012344.25, -0.5}, {512345.75, 4012345.75, 0.5}),
            glm::dvec3(512384.0, 4012288.0, 0.0));
  // Halves round away from zero: centres +-64 on a grid of 128.
  EXPECT_EQ(auto_origin({63.0, -65.0, 0.0}, {65.0, -63.0, 1.0}), glm::dvec3(128.0, -128.0, 0.0));
  // A side of exactly 2^k: ceil(log2 2) = 1, g = 128 (not 256): 100 -> 128.
  EXPECT_EQ(auto_origin({99.0, 0.0, 0.0}, {101.0, 0.0, 0.0}), glm::dvec3(128.0, 0.0, 0.0));
  // A tiny side: the floor 2^-20 gives g = 2^-14, so the centre itself; one point: zero.
  EXPECT_EQ(auto_origin({2.0, 3.0, 4.0}, {2.0, 3.0, 4.0 + std::ldexp(1.0, -30)}),
            glm::dvec3(2.0, 3.0, 4.0));
  EXPECT_EQ(auto_origin({2.0, 3.0, 4.0}, {2.0, 3.0, 4.0}), glm::dvec3(0.0));
}

TEST(ParseOrigin, ValuesAndErrors) {
  EXPECT_EQ(parse_origin("auto").kind, OriginChoice::Kind::automatic);
  EXPECT_EQ(parse_origin("zero").kind, OriginChoice::Kind::zero);
  const OriginChoice g = parse_origin("1,+2.5,-3e6");
  EXPECT_EQ(g.kind, OriginChoice::Kind::given);
  EXPECT_EQ(g.value, glm::dvec3(1.0, 2.5, -3e6));
  for (const std::string bad : {"", "1,2", "1,2,3,4", "1,,3", "nan,0,0", "inf,0,0", "1e400,0,0",
                                "Auto", "1, 2, 3", "0x1,0,0"}) {
    const std::string msg = error_of<InputError>([&] { parse_origin(bad, "--origin"); });
    EXPECT_EQ(msg, "--origin " + bad + ": expected auto, zero or X,Y,Z (three finite numbers)")
        << bad;
  }
}

TEST(PlaceMesh, FloatOffsetsFromTheOriginInDouble) {
  const std::string obj =
      "v 512345.123456 4012345.654321 0.25\nv 512346.123456 4012345.654321 0.25\n"
      "v 512345.123456 4012346.654321 0.25\nf 1 2 3\n";
  const Mesh read = parse_obj(obj, "far.obj");
  EXPECT_EQ(read.origin, glm::dvec3(0.0));
  ASSERT_EQ(read.exact.size(), 3u);
  EXPECT_EQ(read.exact[0], glm::dvec3(512345.123456, 4012345.654321, 0.25));
  EXPECT_EQ(read.vertices[0], glm::vec3(512345.123456f, 4012345.654321f, 0.25f));

  Mesh m = read;
  place_mesh(m, {OriginChoice::Kind::automatic, {}});
  // Side 1: g = 64; 512345.6 / 64 = 8005.4 -> 8005 * 64, 4012346.2 / 64 = 62692.9 -> 62693 * 64.
  EXPECT_EQ(m.origin, glm::dvec3(512320.0, 4012352.0, 0.0));
  EXPECT_TRUE(m.exact.empty());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(m.vertices[i], glm::vec3(read.exact[i] - m.origin)) << i;
  EXPECT_EQ(m.vertices[0], glm::vec3(25.123456f, -6.345679f, 0.25f));

  // Zero keeps the floats as read; a placed mesh placed again moves by its world positions.
  Mesh z = read;
  place_mesh(z, {});
  EXPECT_EQ(z.vertices, read.vertices);
  EXPECT_EQ(z.origin, glm::dvec3(0.0));
  const glm::vec3 before = m.vertices[0];
  place_mesh(m, {OriginChoice::Kind::given, {512000.0, 4012000.0, 0.0}});
  EXPECT_EQ(m.origin, glm::dvec3(512000.0, 4012000.0, 0.0));
  EXPECT_EQ(m.vertices[0], glm::vec3(glm::dvec3(before) + glm::dvec3(320.0, 352.0, 0.0)));

  Mesh far = read;
  const std::string msg = error_of<InputError>([&] {
    place_mesh(far, {OriginChoice::Kind::given, {1e39, 0, 0}});
  });
  EXPECT_EQ(msg, "far.obj: vertex 1 is not a finite float offset from the origin (1e+39, 0, 0)");
}

TEST(ObjReader, ACoordinateReadsAsTheNearestFloatAndAsDouble) {
  // 1 + 2^-24 + 2^-80: above the midpoint between 1 and 1 + 2^-23, so its float is
  // 1 + 2^-23; its double is the midpoint itself, which rounds to 1 (ties to even).
  const std::string x =
      "1.00000005960464477539062582718061255302767487140869206996285356581211090087890625";
  const Mesh m = parse_obj("v " + x + " 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n", "mid.obj");
  EXPECT_EQ(m.vertices[0].x, std::nextafter(1.0f, 2.0f));
  EXPECT_EQ(m.exact[0].x, 1.0 + std::ldexp(1.0, -24));
}

}  // namespace
}  // namespace vkpick
