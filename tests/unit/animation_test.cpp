// glTF animation sampling (scene/animation.h) against values computed by hand from the
// glTF 2.0 specification's formulas, and poses, world matrices and the choice of
// animation (scene/scene_graph.h), read from small documents these tests write.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "format_test_support.h"
#include "load/gltf_scene.h"
#include "load/mesh_readers.h"
#include "scene/animation.h"
#include "scene/scene_graph.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

using nlohmann::json;

AnimationSampler sampler(Interpolation interp, std::vector<double> times,
                         std::vector<glm::dvec4> values) {
  return {interp, std::move(times), std::move(values)};
}

void expect_near4(const glm::dvec4& got, const glm::dvec4& want, double tol = 1e-15) {
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(got[i], want[i], tol) << "component " << i;
}

TEST(Animation, StepHoldsTheKeyAtOrBefore) {
  const auto s =
      sampler(Interpolation::step, {0, 1, 2}, {{1, 0, 0, 0}, {2, 0, 0, 0}, {3, 0, 0, 0}});
  const std::pair<double, double> cases[] = {{-1, 1},    {0, 1}, {0.5, 1}, {1, 2},
                                             {1.999, 2}, {2, 3}, {7, 3}};
  for (auto [tau, x] : cases) EXPECT_EQ(sample(s, AnimatedPath::translation, tau).x, x) << tau;
}

TEST(Animation, LinearTranslationAndClamping) {
  const auto s = sampler(Interpolation::linear, {1, 3}, {{0, 0, 0, 0}, {2, 4, -6, 0}});
  expect_near4(sample(s, AnimatedPath::translation, 2), {1, 2, -3, 0});
  expect_near4(sample(s, AnimatedPath::translation, 1.5), {0.5, 1, -1.5, 0});
  expect_near4(sample(s, AnimatedPath::scale, 2.5), {1.5, 3, -4.5, 0});
  // Before the first key the first value, after the last the last.
  expect_near4(sample(s, AnimatedPath::translation, 0), {0, 0, 0, 0});
  expect_near4(sample(s, AnimatedPath::translation, 3), {2, 4, -6, 0});
  expect_near4(sample(s, AnimatedPath::translation, 99), {2, 4, -6, 0});
}

TEST(Animation, LinearRotationIsSpherical) {
  // Identity to 90 degrees about z; halfway is 45 degrees (a lerp would give a shorter,
  // unnormalized quaternion (0, 0, 0.354, 0.854)).
  const double h = std::sqrt(0.5);
  const auto s = sampler(Interpolation::linear, {0, 1}, {{0, 0, 0, 1}, {0, 0, h, h}});
  const double a = std::numbers::pi / 8;  // half of 45 degrees
  expect_near4(sample(s, AnimatedPath::rotation, 0.5), {0, 0, std::sin(a), std::cos(a)});
  // A quarter of the way: 22.5 degrees.
  expect_near4(sample(s, AnimatedPath::rotation, 0.25), {0, 0, std::sin(a / 2), std::cos(a / 2)});
}

TEST(Animation, SlerpTakesTheShorterArcAcrossANegativeDot) {
  // -q is the same rotation as q: from the identity to -(90 degrees about z) is still the
  // 90 degree turn, so halfway is 45 degrees about +z, not 135 degrees the long way.
  const double h = std::sqrt(0.5);
  const double a = std::numbers::pi / 8;
  const glm::dvec4 q0(0, 0, 0, 1), q1(0, 0, -h, -h);
  expect_near4(slerp_shortest(q0, q1, 0.5), {0, 0, std::sin(a), std::cos(a)});
  // At t = 1 the result is -q1 (= the key's rotation).
  expect_near4(slerp_shortest(q0, q1, 1.0), {0, 0, h, h});
  // Keys that coincide: no division by sin(0).
  expect_near4(slerp_shortest(q0, q0, 0.3), q0);
}

TEST(Animation, CubicSplineHermite) {
  // Keys at 0 and 2 (t_d = 2): key 0 (a0, v0, b0) = (9, 0, 1), key 1 (a1, v1, b1) = (3, 2, 9)
  // (x only; the 9s are never used). At tau = 1: t = 0.5, h00 = 0.5, h10 = 0.125,
  // h01 = 0.5, h11 = -0.125: p = 0 + 2 (0.125)(1) + 0.5 (2) + 2 (-0.125)(3) = 0.5.
  // At tau = 0.5: t = 0.25: p = 2 (0.140625) + 0.15625 (2) + 2 (-0.046875)(3) = 0.3125.
  const auto s =
      sampler(Interpolation::cubic_spline, {0, 2},
              {{9, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {3, 0, 0, 0}, {2, 0, 0, 0}, {9, 0, 0, 0}});
  EXPECT_NEAR(sample(s, AnimatedPath::translation, 1).x, 0.5, 1e-15);
  EXPECT_NEAR(sample(s, AnimatedPath::translation, 0.5).x, 0.3125, 1e-15);
  // Outside the keys: the values, not the tangents.
  EXPECT_EQ(sample(s, AnimatedPath::translation, -1).x, 0.0);
  EXPECT_EQ(sample(s, AnimatedPath::translation, 2).x, 2.0);
  EXPECT_EQ(sample(s, AnimatedPath::translation, 5).x, 2.0);
}

TEST(Animation, CubicSplineRotationIsNormalized) {
  // Zero tangents: p = h00 v0 + h01 v1, then normalized.
  const double h = std::sqrt(0.5);
  const auto s =
      sampler(Interpolation::cubic_spline, {0, 1},
              {{0, 0, 0, 0}, {0, 0, 0, 1}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, h, h}, {0, 0, 0, 0}});
  const glm::dvec4 q = sample(s, AnimatedPath::rotation, 0.5);
  // h00 = h01 = 0.5: (0, 0, h/2, (1 + h)/2), normalized.
  const glm::dvec4 raw(0, 0, h / 2, (1 + h) / 2);
  expect_near4(q, raw / std::sqrt(glm::dot(raw, raw)));
  EXPECT_NEAR(glm::dot(q, q), 1.0, 1e-15);
}

// A parent node (animated translation) with a static child holding a one-triangle mesh.
std::string nested_gltf(const std::string& interpolation = "LINEAR") {
  std::string bin;
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put<float>(bin, f);  // positions
  for (float f : {0.f, 2.f}) put<float>(bin, f);                                     // times
  for (float f : {0.f, 0.f, 0.f, 4.f, 0.f, -2.f}) put<float>(bin, f);                // translations
  json g = {
      {"asset", {{"version", "2.0"}}},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes",
       {{{"name", "parent"}, {"children", {1}}, {"translation", {5, 0, 0}}},
        {{"name", "child"}, {"mesh", 0}, {"translation", {0, 1, 0}}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}}},
      {"animations",
       {{{"name", "slide"},
         {"samplers", {{{"input", 1}, {"output", 2}, {"interpolation", interpolation}}}},
         {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 2}, {"type", "SCALAR"}},
        {{"bufferView", 2}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
        {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 8}},
        {{"buffer", 0}, {"byteOffset", 44}, {"byteLength", 24}}}},
      {"buffers",
       {{{"byteLength", bin.size()},
         {"uri", "data:application/octet-stream;base64," + base64(bin)}}}}};
  return g.dump();
}

TEST(SceneGraph, AnimatedParentMovesItsStaticChild) {
  const SceneGraph g = parse_gltf_scene(nested_gltf(), "nested.gltf", false, "");
  ASSERT_EQ(g.animations.size(), 1u);
  EXPECT_EQ(g.animations[0].duration, 2.0);
  const AnimatedScene scene(std::make_shared<const SceneGraph>(g), std::vector<std::size_t>{0});
  // At tau = 1 the parent is halfway: (2, 0, -1); the child adds (0, 1, 0).
  const Mesh m = scene.mesh_at(1.0);
  EXPECT_EQ(m.vertices[0], glm::vec3(2, 1, -1));
  EXPECT_EQ(m.vertices[1], glm::vec3(3, 1, -1));
  // Before the first key: the first value (0, 0, 0), not the rest translation (5, 0, 0).
  EXPECT_EQ(scene.mesh_at(-1.0).vertices[0], glm::vec3(0, 1, 0));
  // Both nodes move (the child with its parent), in visit order.
  const auto moving = scene.moving_matrices(2.0);
  ASSERT_EQ(moving.size(), 2u);
  EXPECT_EQ(moving[0].name, "parent");
  EXPECT_EQ(moving[1].name, "child");
  EXPECT_EQ(moving[1].world, glm::translate(glm::dmat4(1.0), glm::dvec3(4, 1, -2)));
  // No animation: the rest pose, which is what parse_gltf reads (the same bytes).
  const AnimatedScene rest(std::make_shared<const SceneGraph>(g), std::vector<std::size_t>{});
  EXPECT_EQ(mesh_hash(rest.mesh_at(1.0)),
            mesh_hash(parse_gltf(nested_gltf(), "nested.gltf", false, "")));
  EXPECT_EQ(rest.mesh_at(0).vertices[0], glm::vec3(5, 1, 0));
  EXPECT_FALSE(rest.moves());
}

std::vector<std::size_t> chosen(const SceneGraph& g, const std::string& choice) {
  return choose_animation(g, choice).indices;
}

TEST(SceneGraph, ChooseAnimation) {
  const SceneGraph g = parse_gltf_scene(nested_gltf(), "nested.gltf", false, "");
  using V = std::vector<std::size_t>;
  EXPECT_EQ(chosen(g, ""), V{0});
  EXPECT_EQ(chosen(g, "all"), V{0});
  EXPECT_EQ(chosen(g, "0"), V{0});
  EXPECT_EQ(chosen(g, "slide"), V{0});
  EXPECT_EQ(chosen(g, "none"), V{});
  EXPECT_EQ(choose_animation(g, "").note, "");
  std::string msg = error_of<InputError>([&] { (void)choose_animation(g, "1"); });
  EXPECT_NE(msg.find("nested.gltf: --animation 1 does not exist (it has 1: 0 'slide'; or all, or "
                     "none)"),
            std::string::npos)
      << msg;
  msg = error_of<InputError>([&] { (void)choose_animation(g, "walk"); });
  EXPECT_NE(msg.find("no animation named 'walk'"), std::string::npos) << msg;
  // Without animations, the default, all and none are the rest pose.
  json doc = json::parse(nested_gltf());
  doc.erase("animations");
  const SceneGraph still = parse_gltf_scene(doc.dump(), "still.gltf", false, "");
  ASSERT_TRUE(still.animations.empty());
  for (const char* c : {"", "all", "none"}) EXPECT_EQ(chosen(still, c), V{}) << c;
}

// Three nodes; animations with channels (node, path) and no samplers (the choice reads
// only the targets).
SceneGraph targets_graph(const std::vector<std::vector<std::pair<std::size_t, AnimatedPath>>>& by) {
  SceneGraph g;
  g.source = "t.gltf";
  for (const char* name : {"a", "b", ""}) {
    SceneNode n;
    n.name = name;
    g.nodes.push_back(n);
  }
  for (std::size_t i = 0; i < by.size(); ++i) {
    Animation a;
    a.name = "anim" + std::to_string(i);
    for (auto [node, path] : by[i]) a.channels.push_back({node, path, 0});
    g.animations.push_back(a);
  }
  return g;
}

TEST(SceneGraph, DefaultIsAllWhereNoPropertyIsTargetedTwice) {
  using P = AnimatedPath;
  using V = std::vector<std::size_t>;
  // One node's translation and another path of it, another node: no conflict.
  const SceneGraph g = targets_graph(
      {{{0, P::translation}}, {{0, P::rotation}, {1, P::translation}}, {}, {{2, P::scale}}});
  EXPECT_EQ(animation_conflict(g), std::nullopt);
  EXPECT_EQ(chosen(g, ""), (V{0, 1, 2, 3}));
  EXPECT_EQ(chosen(g, "all"), (V{0, 1, 2, 3}));
  EXPECT_EQ(choose_animation(g, "").note, "");
  EXPECT_EQ(chosen(g, "2"), V{2});
}

TEST(SceneGraph, ConflictingAnimationsPlayTheFirstAndRefuseAll) {
  using P = AnimatedPath;
  using V = std::vector<std::size_t>;
  const SceneGraph g = targets_graph({{{0, P::translation}},
                                      {{1, P::rotation}},
                                      {{2, P::scale}, {1, P::rotation}},
                                      {{2, P::scale}}});
  // The first property two animations target, in animation and channel order.
  EXPECT_EQ(animation_conflict(g),
            "animations 1 'anim1' and 2 'anim2' both target the rotation of node 1 'b'");
  const AnimationChoice def = choose_animation(g, "");
  EXPECT_EQ(def.indices, V{0});
  EXPECT_EQ(def.note,
            "t.gltf: plays animation 0 'anim0' of 4, not all: animations 1 'anim1' and 2 'anim2' "
            "both target the rotation of node 1 'b' (choose with --animation INDEX|NAME)");
  const std::string msg = error_of<InputError>([&] { (void)choose_animation(g, "all"); });
  EXPECT_EQ(msg,
            "t.gltf: --animation all: animations 1 'anim1' and 2 'anim2' both target the rotation "
            "of node 1 'b', so they cannot play together; choose one with --animation INDEX|NAME");
  EXPECT_EQ(chosen(g, "anim3"), V{3});
  EXPECT_EQ(choose_animation(g, "1").note, "");
  // A node without a name is its index.
  EXPECT_EQ(animation_conflict(targets_graph({{{2, P::scale}}, {{2, P::scale}}})),
            "animations 0 'anim0' and 1 'anim1' both target the scale of node 2");
}

TEST(SceneGraph, AllPlaysEveryAnimationOnTheOneClock) {
  SceneGraph g = parse_gltf_scene(nested_gltf(), "nested.gltf", false, "");
  // A second animation: the child's scale, STEP (1, 1, 1) from 0 and (3, 1, 1) from 1.
  Animation grow;
  grow.name = "grow";
  grow.samplers.push_back(sampler(Interpolation::step, {0, 1}, {{1, 1, 1, 0}, {3, 1, 1, 0}}));
  grow.channels.push_back({1, AnimatedPath::scale, 0});
  grow.duration = 1;
  g.animations.push_back(grow);
  const auto graph = std::make_shared<const SceneGraph>(g);
  const AnimationChoice c = choose_animation(*graph, "");
  ASSERT_EQ(c.indices, (std::vector<std::size_t>{0, 1}));
  const AnimatedScene all(graph, c.indices);
  EXPECT_EQ(all.animation_id(), "all");
  EXPECT_EQ(all.duration(), 2.0);  // the longer one's
  ASSERT_EQ(all.animation()->channels.size(), 2u);
  EXPECT_EQ(all.animation()->channels[1].sampler, 1u);  // the second's sampler, after the first's
  // At tau = 0.5: parent (1, 0, -0.5), child scale 1: vertex 1 = (1, 0, 0) + (0, 1, 0) + parent.
  EXPECT_EQ(all.mesh_at(0.5).vertices[1], glm::vec3(2, 1, -0.5));
  // At tau = 2 the grow animation has ended at 1 and holds its last key (3, 1, 1):
  // vertex 1 = (3, 0, 0) + (0, 1, 0) + (4, 0, -2).
  EXPECT_EQ(all.mesh_at(2.0).vertices[1], glm::vec3(7, 1, -2));
  EXPECT_EQ(all.mesh_at(2.0).vertices[0], glm::vec3(4, 1, -2));
  // The parent and its child move: both are listed.
  EXPECT_EQ(all.moving_matrices(2.0).size(), 2u);
  // One animation: its index.
  EXPECT_EQ(AnimatedScene(graph, {1}).animation_id(), 1);
  EXPECT_EQ(AnimatedScene(graph, {1}).mesh_at(2.0).vertices[1], glm::vec3(8, 1, 0));
}

TEST(SceneGraph, RefusesBadInterpolation) {
  const std::string msg = error_of<InputError>(
      [] { (void)parse_gltf_scene(nested_gltf("SMOOTH"), "n.gltf", false, ""); });
  EXPECT_NE(msg.find("n.gltf: animation 0 'slide' sampler 0: interpolation 'SMOOTH'"),
            std::string::npos)
      << msg;
}

TEST(SceneGraph, CubicSplineNeedsThreeValuesAKey) {
  const std::string msg = error_of<InputError>(
      [] { (void)parse_gltf_scene(nested_gltf("CUBICSPLINE"), "n.gltf", false, ""); });
  EXPECT_NE(msg.find("2 values for 2 key times; CUBICSPLINE needs 6"), std::string::npos) << msg;
}

}  // namespace
}  // namespace vkpick::test
