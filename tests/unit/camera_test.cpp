#include "scene/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <glm/gtc/matrix_transform.hpp>

#include "base/errors.h"
#include "load/camera_file.h"
#include "test_support.h"

namespace vkpick {
namespace {

using nlohmann::json;
using test::error_of;

constexpr float kTol = 1e-6f;

json frustum_json(double l, double r, double b, double t, double n, double f) {
  return {{"l", l}, {"r", r}, {"b", b}, {"t", t}, {"n", n}, {"f", f}};
}

json static_camera(json eye, json at) {
  return {{"eye", eye},
          {"at", at},
          {"width", 64},
          {"height", 48},
          {"frustum", frustum_json(-1, 1, -0.75, 0.75, 1, 100)}};
}

json animated_camera() {
  return {
      {"o0", {0, 0, 4}}, {"o1", {4, 0, 4}}, {"a0", {0, 0, 0}},
      {"a1", {4, 0, 0}}, {"duration", 2.0}, {"up", {0, 1, 0}},
      {"width", 64},     {"height", 48},    {"frustum", frustum_json(-1, 1, -0.75, 0.75, 1, 100)}};
}

// animated_camera with the eye moving from o0 to o1 about a look-at point fixed at the
// origin.
CameraSpec orbit_camera(json o0, json o1, double duration) {
  json j = animated_camera();
  j["o0"] = std::move(o0);
  j["o1"] = std::move(o1);
  j["a0"] = {0, 0, 0};
  j["a1"] = {0, 0, 0};
  j["duration"] = duration;
  return parse_camera(j, "test");
}

ViewFrame static_frame(json eye, json at, json up = nullptr) {
  json j = static_camera(eye, at);
  if (!up.is_null()) j["up"] = up;
  return view_frame_at(parse_camera(j, "test"), 0.0);
}

void expect_translation(const ViewFrame& f, glm::vec3 want) {
  EXPECT_NEAR(f.view[3][0], want.x, 1e-5f);
  EXPECT_NEAR(f.view[3][1], want.y, 1e-5f);
  EXPECT_NEAR(f.view[3][2], want.z, 1e-5f);
  EXPECT_EQ(f.view[3][3], 1.0f);
}

// Frames worked out by hand: z = n/|n|, x = (u x n)/|u x n|, y = z x x.
TEST(CameraFrame, LookingDownMinusZ) {
  ViewFrame f = static_frame({0, 0, 5}, {0, 0, 0});
  EXPECT_VEC3_NEAR(f.z, glm::vec3(0, 0, 1), kTol);
  EXPECT_VEC3_NEAR(f.x, glm::vec3(1, 0, 0), kTol);
  EXPECT_VEC3_NEAR(f.y, glm::vec3(0, 1, 0), kTol);
  expect_translation(f, {0, 0, -5});
}

TEST(CameraFrame, LookingDownMinusXFromPlusX) {
  // n = (3,0,0); u x n = (0,1,0) x (3,0,0) = (0,0,-3).
  ViewFrame f = static_frame({3, 0, 0}, {0, 0, 0});
  EXPECT_VEC3_NEAR(f.z, glm::vec3(1, 0, 0), kTol);
  EXPECT_VEC3_NEAR(f.x, glm::vec3(0, 0, -1), kTol);
  EXPECT_VEC3_NEAR(f.y, glm::vec3(0, 1, 0), kTol);
  expect_translation(f, {0, 0, -3});
}

TEST(CameraFrame, Diagonal) {
  // n = (1,1,1); u x n = (1,0,-1); y = (1,1,1) x (1,0,-1) / sqrt(6) = (-1,2,-1)/sqrt(6).
  ViewFrame f = static_frame({1, 1, 1}, {0, 0, 0});
  const float s3 = std::sqrt(3.0f), s2 = std::sqrt(2.0f), s6 = std::sqrt(6.0f);
  EXPECT_VEC3_NEAR(f.z, glm::vec3(1, 1, 1) / s3, kTol);
  EXPECT_VEC3_NEAR(f.x, glm::vec3(1, 0, -1) / s2, kTol);
  EXPECT_VEC3_NEAR(f.y, glm::vec3(-1, 2, -1) / s6, kTol);
  expect_translation(f, {0, 0, -s3});
}

TEST(CameraFrame, OffsetEyeTranslation) {
  ViewFrame f = static_frame({2, 3, 4}, {2, 3, -6});
  EXPECT_VEC3_NEAR(f.z, glm::vec3(0, 0, 1), kTol);
  EXPECT_VEC3_NEAR(f.x, glm::vec3(1, 0, 0), kTol);
  EXPECT_VEC3_NEAR(f.y, glm::vec3(0, 1, 0), kTol);
  expect_translation(f, {-2, -3, -4});
}

TEST(CameraFrame, CustomUp) {
  // up = +z, looking along +y from (0,-5,0): u x n = (0,0,1) x (0,-5,0) = (5,0,0).
  ViewFrame f = static_frame({0, -5, 0}, {0, 0, 0}, {0, 0, 1});
  EXPECT_VEC3_NEAR(f.z, glm::vec3(0, -1, 0), kTol);
  EXPECT_VEC3_NEAR(f.x, glm::vec3(1, 0, 0), kTol);
  EXPECT_VEC3_NEAR(f.y, glm::vec3(0, 0, 1), kTol);
  expect_translation(f, {0, 0, -5});
}

TEST(CameraFrame, UpNeedNotBeUnitOrOrthogonal) {
  // Only the direction of u x n matters.
  ViewFrame f = static_frame({0, 0, 5}, {0, 0, 0}, {0, 7, 3});
  EXPECT_VEC3_NEAR(f.x, glm::vec3(1, 0, 0), kTol);
  EXPECT_VEC3_NEAR(f.y, glm::vec3(0, 1, 0), kTol);
}

TEST(CameraFrame, MatrixEqualsLookAtRH) {
  const glm::vec3 cases[][3] = {{{0, 0, 5}, {0, 0, 0}, {0, 1, 0}},
                                {{1, 2, 3}, {-4, 0.5f, 2}, {0, 1, 0}},
                                {{-3, 7, 1}, {2, -1, -8}, {0.2f, 1, -0.3f}},
                                {{10, 0.1f, -4}, {0, 0, 0}, {0, 0, 1}},
                                {{0.25f, -2, 9}, {0.5f, -2.5f, 1}, {1, 1, 0}}};
  for (const auto& c : cases) {
    json j = static_camera({c[0].x, c[0].y, c[0].z}, {c[1].x, c[1].y, c[1].z});
    j["up"] = {c[2].x, c[2].y, c[2].z};
    ViewFrame f = view_frame_at(parse_camera(j, "test"), 0.0);
    const glm::mat4 want = glm::lookAtRH(c[0], c[1], c[2]);
    for (int col = 0; col < 4; ++col)
      for (int row = 0; row < 4; ++row)
        EXPECT_NEAR(f.view[col][row], want[col][row], 1e-5f) << "col " << col << " row " << row;
    // The eye maps to the origin and the look-at point onto -z at distance |n|.
    const glm::vec4 e = f.view * glm::vec4(c[0], 1);
    const glm::vec4 a = f.view * glm::vec4(c[1], 1);
    EXPECT_VEC3_NEAR(glm::vec3(e), glm::vec3(0), 1e-5f);
    EXPECT_VEC3_NEAR(glm::vec3(a), glm::vec3(0, 0, -glm::length(c[0] - c[1])), 1e-4f);
  }
}

TEST(CameraAnimation, InterpolatesAtStartMiddleEnd) {
  CameraSpec c = parse_camera(animated_camera(), "test");  // s = 2
  ViewFrame f0 = view_frame_at(c, 0.0);
  ViewFrame fm = view_frame_at(c, 1.0);
  ViewFrame f1 = view_frame_at(c, 2.0);
  EXPECT_EQ(f0.eye, glm::vec3(0, 0, 4));
  EXPECT_EQ(f0.at, glm::vec3(0, 0, 0));
  EXPECT_EQ(fm.eye, glm::vec3(2, 0, 4));
  EXPECT_EQ(fm.at, glm::vec3(2, 0, 0));
  EXPECT_EQ(f1.eye, glm::vec3(4, 0, 4));
  EXPECT_EQ(f1.at, glm::vec3(4, 0, 0));
  EXPECT_EQ(fm.tau, 1.0);
  expect_translation(fm, {-2, 0, -4});
  EXPECT_VEC3_NEAR(fm.z, glm::vec3(0, 0, 1), kTol);
}

TEST(CameraAnimation, DirectionChangesAlongTheWay) {
  // Orbit a quarter turn: o from (0,0,5) to (5,0,0) around a fixed look-at point.
  CameraSpec c = orbit_camera({0, 0, 5}, {5, 0, 0}, 10.0);
  ViewFrame f = view_frame_at(c, 5.0);
  EXPECT_VEC3_NEAR(f.eye, glm::vec3(2.5f, 0, 2.5f), kTol);
  const float r2 = std::sqrt(2.0f);
  EXPECT_VEC3_NEAR(f.z, glm::vec3(1, 0, 1) / r2, kTol);
  EXPECT_VEC3_NEAR(f.x, glm::vec3(1, 0, -1) / r2, kTol);
  EXPECT_VEC3_NEAR(f.y, glm::vec3(0, 1, 0), kTol);
  // tau = 2.5: lam = 1/4, eye = (1.25, 0, 3.75).
  EXPECT_VEC3_NEAR(view_frame_at(c, 2.5).eye, glm::vec3(1.25f, 0, 3.75f), kTol);
}

TEST(CameraAnimation, TimeOutsideTheAnimationIsAnError) {
  CameraSpec c = parse_camera(animated_camera(), "test");
  for (double tau : {-0.5, -1e-9, 2.0000001, 100.0}) {
    std::string msg = error_of<InputError>([&] { view_frame_at(c, tau); });
    EXPECT_NE(msg.find("tau="), std::string::npos) << msg;
  }
  EXPECT_NE(error_of<InputError>([&] { view_frame_at(c, -0.5); }).find("-0.5"), std::string::npos);
  error_of<InputError>([&] { view_frame_at(c, std::numeric_limits<double>::quiet_NaN()); });
  error_of<InputError>([&] { view_frame_at(c, std::numeric_limits<double>::infinity()); });
}

TEST(CameraAnimation, StaticCameraAcceptsAnyTime) {
  CameraSpec c = parse_camera(static_camera({0, 0, 5}, {0, 0, 0}), "test");
  EXPECT_TRUE(c.is_static);
  for (double tau : {-3.0, 0.0, 1e6}) EXPECT_EQ(view_frame_at(c, tau).eye, glm::vec3(0, 0, 5));
  error_of<InputError>([&] { view_frame_at(c, std::numeric_limits<double>::quiet_NaN()); });
}

TEST(CameraAnimation, EyeAtLookAtThrowsNamingTau) {
  CameraSpec c = orbit_camera({0, 0, 1}, {0, 0, -1}, 3.0);
  EXPECT_NO_THROW(view_frame_at(c, 1.0));
  std::string msg = error_of<InputError>([&] { view_frame_at(c, 1.5); });
  EXPECT_NE(msg.find("tau=1.5"), std::string::npos) << msg;
  // A static camera with eye == at fails at every time.
  CameraSpec s = parse_camera(static_camera({1, 2, 3}, {1, 2, 3}), "test");
  msg = error_of<InputError>([&] { view_frame_at(s, 0.25); });
  EXPECT_NE(msg.find("tau=0.25"), std::string::npos) << msg;
}

TEST(CameraAnimation, UpParallelToViewThrowsNamingTau) {
  // The eye passes straight above the look-at point at tau = 2.
  CameraSpec c = orbit_camera({-1, 5, 0}, {1, 5, 0}, 4.0);
  EXPECT_NO_THROW(view_frame_at(c, 1.0));
  std::string msg = error_of<InputError>([&] { view_frame_at(c, 2.0); });
  EXPECT_NE(msg.find("tau=2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("parallel"), std::string::npos) << msg;
  msg = error_of<InputError>([&] {
    view_frame_at(parse_camera(static_camera({0, -2, 0}, {0, 0, 0}), "t"), 0.0);
  });
  EXPECT_NE(msg.find("parallel"), std::string::npos) << msg;
}

TEST(CameraJson, FrustumIsKeptAsGiven) {
  json j = static_camera({0, 0, 5}, {0, 0, 0});
  j["frustum"] = frustum_json(-0.5, 1.5, -0.25, 0.75, 0.5, 20);
  CameraSpec c = parse_camera(j, "test");
  EXPECT_EQ(c.frustum.l, -0.5f);
  EXPECT_EQ(c.frustum.r, 1.5f);
  EXPECT_EQ(c.frustum.b, -0.25f);
  EXPECT_EQ(c.frustum.t, 0.75f);
  EXPECT_EQ(c.frustum.n, 0.5f);
  EXPECT_EQ(c.frustum.f, 20.0f);
  EXPECT_FALSE(c.fovy_deg.has_value());
  EXPECT_EQ(c.width, 64u);
  EXPECT_EQ(c.height, 48u);
  EXPECT_EQ(c.up, glm::vec3(0, 1, 0));  // the default
  EXPECT_EQ(c.source, j);
}

TEST(CameraJson, FovyConversion) {
  // fovy 90: t = n tan(45 deg) = n; aspect 640/480.
  json j = static_camera({0, 0, 5}, {0, 0, 0});
  j.erase("frustum");
  j["width"] = 640;
  j["height"] = 480;
  j["fovy_deg"] = 90.0;
  j["near"] = 1.0;
  j["far"] = 50.0;
  CameraSpec c = parse_camera(j, "test");
  ASSERT_TRUE(c.fovy_deg.has_value());
  EXPECT_EQ(*c.fovy_deg, 90.0);
  EXPECT_NEAR(c.frustum.t, 1.0f, 1e-6f);
  EXPECT_NEAR(c.frustum.b, -1.0f, 1e-6f);
  EXPECT_NEAR(c.frustum.r, 4.0f / 3.0f, 1e-6f);
  EXPECT_NEAR(c.frustum.l, -4.0f / 3.0f, 1e-6f);
  EXPECT_EQ(c.frustum.n, 1.0f);
  EXPECT_EQ(c.frustum.f, 50.0f);
  // fovy 60, near 2, 100x50: t = 2 tan(30 deg) = 2/sqrt(3) = 1.1547005, r = 2t.
  j["fovy_deg"] = 60.0;
  j["near"] = 2.0;
  j["width"] = 100;
  j["height"] = 50;
  c = parse_camera(j, "test");
  EXPECT_NEAR(c.frustum.t, 1.1547005f, 1e-6f);
  EXPECT_NEAR(c.frustum.b, -1.1547005f, 1e-6f);
  EXPECT_NEAR(c.frustum.r, 2.309401f, 1e-6f);
  EXPECT_NEAR(c.frustum.l, -2.309401f, 1e-6f);
}

// Each broken camera must fail with a message that names the offending key or rule.
struct BadCase {
  const char* what;
  json j;
  const char* expect_in_message;
};

TEST(CameraJson, Errors) {
  auto with = [](json j, const std::string& key, json v) {
    j[key] = v;
    return j;
  };
  auto without = [](json j, const std::string& key) {
    j.erase(key);
    return j;
  };
  auto frustum_with = [](json j, const std::string& key, json v) {
    j["frustum"][key] = v;
    return j;
  };
  const json a = animated_camera();
  const json s = static_camera({0, 0, 5}, {0, 0, 0});
  json fovy = without(s, "frustum");
  fovy["fovy_deg"] = 60.0;
  fovy["near"] = 0.1;
  fovy["far"] = 10.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  const BadCase cases[] = {
      {"not an object", json::array({1, 2}), "object"},
      {"unknown key", with(a, "widht", 3), "widht"},
      {"unknown frustum key", frustum_with(a, "near", 1.0), "near"},
      {"missing width", without(a, "width"), "width"},
      {"missing height", without(a, "height"), "height"},
      {"missing o1", without(a, "o1"), "o1"},
      {"missing a0", without(a, "a0"), "a0"},
      {"missing duration", without(a, "duration"), "duration"},
      {"missing at", without(s, "at"), "at"},
      {"missing frustum", without(a, "frustum"), "frustum"},
      {"missing frustum.f",
       [&] {
         json j = a;
         j["frustum"].erase("f");
         return j;
       }(),
       "frustum.f"},
      {"missing far", without(fovy, "far"), "far"},
      {"near without fovy", with(without(fovy, "fovy_deg"), "near", 0.1), "fovy_deg"},
      {"both frustum and fovy", with(a, "fovy_deg", 60.0), "not both"},
      {"mixing eye with o0", with(a, "eye", json::array({0, 0, 1})), "mixes"},
      {"mixing at with o0", with(s, "o0", json::array({0, 0, 1})), "mixes"},
      {"width as string", with(a, "width", "640"), "width"},
      {"width fractional", with(a, "width", 64.5), "width"},
      {"width negative", with(a, "width", -64), "width"},
      {"width zero", with(a, "width", 0), "width"},
      {"height zero", with(a, "height", 0), "height"},
      {"width too large", with(a, "width", 32769), "32768"},
      {"too many pixels", with(with(a, "width", 32768), "height", 8193), "2^28"},
      {"vector of 2", with(a, "o0", json::array({1, 2})), "o0"},
      {"vector of 4", with(a, "a1", json::array({1, 2, 3, 4})), "a1"},
      {"vector of strings", with(a, "o1", json::array({"1", "2", "3"})), "o1"},
      {"vector as number", with(a, "up", 1), "up"},
      {"boolean coordinate", with(a, "o0", json::array({true, 0, 0})), "o0"},
      {"NaN coordinate", with(a, "o0", json::array({nan, 0, 0})), "o0"},
      {"infinite coordinate", with(a, "a0", json::array({0, inf, 0})), "a0"},
      {"coordinate beyond float", with(a, "o1", json::array({1e39, 0, 0})), "float"},
      {"zero up", with(a, "up", json::array({0, 0, 0})), "up"},
      {"duration zero", with(a, "duration", 0.0), "duration"},
      {"duration negative", with(a, "duration", -1.0), "duration"},
      {"duration string", with(a, "duration", "2"), "duration"},
      {"duration NaN", with(a, "duration", nan), "duration"},
      {"static duration zero", with(s, "duration", 0), "duration"},
      {"n zero", frustum_with(a, "n", 0.0), "n > 0"},
      {"n negative", frustum_with(a, "n", -1.0), "n > 0"},
      {"n underflows float", frustum_with(a, "n", 1e-50), "n > 0"},
      {"f equal n", frustum_with(a, "f", 1.0), "f > n"},
      {"f below n", frustum_with(a, "f", 0.5), "f > n"},
      {"l equal r", frustum_with(a, "l", 1.0), "l < r"},
      {"l above r", frustum_with(a, "l", 2.0), "l < r"},
      {"b equal t", frustum_with(a, "b", 0.75), "b < t"},
      {"b above t", frustum_with(a, "t", -0.8), "b < t"},
      {"frustum value string", frustum_with(a, "l", "-1"), "frustum.l"},
      {"frustum not object", with(a, "frustum", json::array({-1, 1, -1, 1, 1, 10})), "frustum"},
      {"frustum too wide", with(a, "frustum", frustum_json(-3e38, 3e38, -1, 1, 1, 10)), "wide"},
      {"fovy zero", with(fovy, "fovy_deg", 0.0), "fovy_deg"},
      {"fovy 180", with(fovy, "fovy_deg", 180.0), "fovy_deg"},
      {"fovy negative", with(fovy, "fovy_deg", -30.0), "fovy_deg"},
      {"fovy string", with(fovy, "fovy_deg", "60"), "fovy_deg"},
      {"near zero", with(fovy, "near", 0.0), "near"},
      {"far below near", with(fovy, "far", 0.05), "far"},
  };
  for (const BadCase& c : cases) {
    std::string msg = error_of<InputError>([&] { parse_camera(c.j, "cam.json"); });
    EXPECT_NE(msg.find(c.expect_in_message), std::string::npos)
        << c.what << ": message was: " << msg;
    EXPECT_EQ(msg.rfind("cam.json: ", 0), 0u) << c.what << ": message was: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << c.what;
  }
}

TEST(CameraJson, LimitsThatAreStillValid) {
  json j = animated_camera();
  j["width"] = 32768;
  j["height"] = 8192;  // exactly 2^28 pixels
  EXPECT_NO_THROW(parse_camera(j, "t"));
  j["width"] = 1;
  j["height"] = 1;
  EXPECT_NO_THROW(parse_camera(j, "t"));
  json s = static_camera({0, 0, 5}, {0, 0, 0});
  s["duration"] = 3.5;  // allowed for a static camera, and ignored by view_frame_at
  CameraSpec c = parse_camera(s, "t");
  EXPECT_EQ(c.duration, 3.5);
  EXPECT_NO_THROW(view_frame_at(c, 7.0));
}

TEST(CameraJson, FileErrorsNameTheFile) {
  test::TempFile bad("broken.json", "{\"eye\": [0, 0, 5],\n \"at\": [0, 0 0]}");
  std::string msg = error_of<InputError>([&] { load_camera_file(bad.path()); });
  EXPECT_NE(msg.find(bad.path()), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;

  test::TempFile dup("dup.json", R"({"eye": [0,0,5], "at": [0,0,0], "width": 4, "width": 8,
      "height": 4, "frustum": {"l":-1,"r":1,"b":-1,"t":1,"n":1,"f":9}})");
  msg = error_of<InputError>([&] { load_camera_file(dup.path()); });
  EXPECT_NE(msg.find("duplicate key \"width\""), std::string::npos) << msg;

  test::TempFile unknown("typo.json", R"({"eye": [0,0,5], "at": [0,0,0], "width": 4,
      "height": 4, "frustum": {"l":-1,"r":1,"b":-1,"t":1,"n":1,"f":9}, "fovy": 3})");
  msg = error_of<InputError>([&] { load_camera_file(unknown.path()); });
  EXPECT_NE(msg.find(unknown.path() + ": "), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"fovy\""), std::string::npos) << msg;

  msg = error_of<InputError>([&] { load_camera_file("/nonexistent/cam.json"); });
  EXPECT_NE(msg.find("/nonexistent/cam.json"), std::string::npos) << msg;
}

TEST(CameraJson, LoadsAFile) {
  test::TempFile f("cam.json", R"({
    "o0": [0, 1, 5], "o1": [2, 1, 5], "a0": [0, 1, 0], "a1": [2, 1, 0], "duration": 8,
    "width": 320, "height": 200, "fovy_deg": 45, "near": 0.5, "far": 80 })");
  CameraSpec c = load_camera_file(f.path());
  EXPECT_FALSE(c.is_static);
  EXPECT_EQ(c.o1, glm::vec3(2, 1, 5));
  EXPECT_EQ(c.duration, 8.0);
  EXPECT_EQ(c.width, 320u);
  EXPECT_EQ(c.frustum.n, 0.5f);
  EXPECT_EQ(view_frame_at(c, 4.0).eye, glm::vec3(1, 1, 5));
}

// Every field of a camera read back from its file equals the original's.
void expect_same_camera(const CameraSpec& back, const CameraSpec& c) {
  EXPECT_EQ(back.o0, c.o0);
  EXPECT_EQ(back.o1, c.o1);
  EXPECT_EQ(back.a0, c.a0);
  EXPECT_EQ(back.a1, c.a1);
  EXPECT_EQ(back.up, c.up);
  EXPECT_EQ(back.duration, c.duration);
  EXPECT_EQ(back.is_static, c.is_static);
  EXPECT_EQ(back.width, c.width);
  EXPECT_EQ(back.height, c.height);
  EXPECT_EQ(back.fovy_deg, c.fovy_deg);
  EXPECT_EQ(back.frustum.l, c.frustum.l);
  EXPECT_EQ(back.frustum.r, c.frustum.r);
  EXPECT_EQ(back.frustum.b, c.frustum.b);
  EXPECT_EQ(back.frustum.t, c.frustum.t);
  EXPECT_EQ(back.frustum.n, c.frustum.n);
  EXPECT_EQ(back.frustum.f, c.frustum.f);
}

TEST(CameraJson, CanonicalFormReadsBackTheSame) {
  json fovy_cam = animated_camera();
  fovy_cam.erase("frustum");
  fovy_cam["fovy_deg"] = 37.5;
  fovy_cam["near"] = 0.1;
  fovy_cam["far"] = 1000.0;
  json s = static_camera({0.1, -2.5, 3}, {1, 1, 1});
  s["up"] = {0, 0, 1};
  for (const json& given : {animated_camera(), fovy_cam, s}) {
    const CameraSpec c = parse_camera(given, "t");
    const json out = camera_to_json(c);
    const CameraSpec back = parse_camera(out, "t");
    expect_same_camera(back, c);
  }
  // The canonical form spells floats briefly and keeps the form given.
  const json out = camera_to_json(parse_camera(s, "t"));
  EXPECT_EQ(out["eye"].dump(), "[0.1,-2.5,3.0]");
  EXPECT_FALSE(out.contains("o0"));
  EXPECT_FALSE(out.contains("duration"));
  EXPECT_EQ(out["frustum"]["b"].dump(), "-0.75");
  const json fo = camera_to_json(parse_camera(fovy_cam, "t"));
  EXPECT_EQ(fo["fovy_deg"], 37.5);
  EXPECT_EQ(fo["near"].dump(), "0.1");
  EXPECT_FALSE(fo.contains("frustum"));
}

TEST(CameraGpuView, FieldsComeFromFrameAndSpec) {
  json j = static_camera({3, 0, 0}, {0, 0, 0});
  j["frustum"] = frustum_json(-1, 3, -2, 1, 2, 9);
  j["width"] = 7;
  j["height"] = 5;
  CameraSpec c = parse_camera(j, "t");
  gpu::View v = make_gpu_view(view_frame_at(c, 0), c);
  EXPECT_EQ(glm::vec3(v.eye), glm::vec3(3, 0, 0));
  EXPECT_VEC3_NEAR(glm::vec3(v.x), glm::vec3(0, 0, -1), kTol);
  EXPECT_VEC3_NEAR(glm::vec3(v.y), glm::vec3(0, 1, 0), kTol);
  EXPECT_VEC3_NEAR(glm::vec3(v.z), glm::vec3(1, 0, 0), kTol);
  EXPECT_EQ(v.frustum, glm::vec4(-1, 3, -2, 1));
  EXPECT_EQ(v.depth, glm::vec4(2, 9, 0, 0));
  EXPECT_EQ(v.size, glm::uvec4(7, 5, 0, 0));
}

}  // namespace
}  // namespace vkpick

namespace vkpick {
namespace {

Mesh mesh_of(std::initializer_list<glm::vec3> corners, const std::string& name = "m.obj") {
  MeshBuilder b(name);
  b.object("default");
  std::vector<std::uint32_t> ids;
  for (const glm::vec3& p : corners) ids.push_back(b.vertex(p));
  for (std::size_t i = 0; i + 2 < ids.size(); i += 3) b.triangle(ids[i], ids[i + 1], ids[i + 2]);
  return std::move(b).finish();
}

TEST(DefaultCamera, FramesTheBoundingSphereFromPlusZ) {
  // Box (-1, -2, 0) .. (3, 2, 2): c = (1, 0, 1), r = |(4, 4, 2)| / 2 = 3.
  const CameraSpec c = default_camera(mesh_of({{-1, -2, 0}, {3, 2, 2}, {0, 0, 1}}));
  EXPECT_TRUE(c.is_static);
  EXPECT_EQ(c.o0, glm::vec3(1, 0, 7));  // c + (0, 0, 2r)
  EXPECT_EQ(c.a0, glm::vec3(1, 0, 1));
  EXPECT_EQ(c.up, glm::vec3(0, 1, 0));
  EXPECT_EQ(c.width, 640u);
  EXPECT_EQ(c.height, 480u);
  EXPECT_EQ(c.fovy_deg.value_or(0), 60.0);
  EXPECT_EQ(c.frustum.n, 1.5f);   // r / 2
  EXPECT_EQ(c.frustum.f, 18.0f);  // 6 r
  EXPECT_EQ(c.duration, 0.0);
}

TEST(DefaultCamera, ReadsBackFromItsCameraFile) {
  const CameraSpec c =
      default_camera(mesh_of({{0.1f, 0.2f, 0.3f}, {1.7f, -3.1f, 0.9f}, {-2.3f, 0.4f, 5.5f}}));
  const CameraSpec back = parse_camera(camera_to_json(c), "back.json");
  expect_same_camera(back, c);
  EXPECT_EQ(camera_to_json(back), camera_to_json(c));
}

TEST(DefaultCamera, OnePointMeshGetsTheFloorRadius) {
  // Every vertex at (0, 0, 5): r = 0 is raised to 1e-4 * max(1, 5) = 5e-4.
  const CameraSpec c = default_camera(mesh_of({{0, 0, 5}, {0, 0, 5}, {0, 0, 5}}));
  EXPECT_EQ(c.a0, glm::vec3(0, 0, 5));
  EXPECT_EQ(c.o0, glm::vec3(0, 0, static_cast<float>(5.0 + 1e-3)));
  EXPECT_GT(c.frustum.n, 0.0f);
  EXPECT_GT(c.frustum.f, c.frustum.n);
  EXPECT_NO_THROW(view_frame_at(c, 0.0));
  // Far from the origin too: the eye stays distinct from the look-at point in float.
  const CameraSpec far = default_camera(mesh_of({{0, 0, 1e15f}, {0, 0, 1e15f}, {0, 0, 1e15f}}));
  EXPECT_GT(far.o0.z, far.a0.z);
  EXPECT_NO_THROW(view_frame_at(far, 0.0));
  // Beyond about 9e22 the floor radius gives a view frame that overflows float: refused.
  const std::string e = error_of<InputError>([] {
    default_camera(mesh_of({{0, 0, 1e30f}, {0, 0, 1e30f}, {0, 0, 1e30f}}, "point.obj"));
  });
  EXPECT_NE(e.find("point.obj: default camera: the mesh"), std::string::npos) << e;
  EXPECT_NE(e.find("give --camera"), std::string::npos) << e;
}

TEST(DefaultCamera, RefusesMeshesTooLargeForFloat) {
  const std::string e = error_of<InputError>([] {
    default_camera(mesh_of({{-3e38f, -3e38f, 0}, {3e38f, 3e38f, 1}, {0, 0, 3e38f}}, "huge.obj"));
  });
  // Large but finite in float everywhere except the view frame's squared length.
  EXPECT_NE(error_of<InputError>([] {
              default_camera(mesh_of({{0, 0, 0}, {3e19f, 0, 0}, {0, 3e19f, 0}}));
            }).find("--camera"),
            std::string::npos);
  EXPECT_NE(e.find("huge.obj"), std::string::npos) << e;
  EXPECT_NE(e.find("--camera"), std::string::npos) << e;
}

TEST(DefaultCamera, RefusesAMeshWithoutTriangles) {
  Mesh empty;
  empty.source = "empty.obj";
  const std::string e = error_of<InputError>([&] { default_camera(empty); });
  EXPECT_NE(e.find("no triangles"), std::string::npos) << e;
}

}  // namespace
}  // namespace vkpick
