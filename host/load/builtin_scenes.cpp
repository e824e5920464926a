#include "load/builtin_scenes.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <array>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <memory>
#include <numbers>
#include <string_view>

#include "base/errors.h"
#include "load/gltf_scene.h"

namespace vkpick {
namespace {

constexpr std::uint32_t kMaxSpheres = 100000;
constexpr std::uint32_t kDefaultSpheres = 1000;
constexpr const char* kValid =
    "valid: orbit, room, spheres?n=N (N in 1..100000, default 1000), tri";

// The shapes the scenes are made of, added to a MeshBuilder.
class Shapes {
 public:
  explicit Shapes(std::string source) : mesh_(std::move(source)) {}

  void object(const std::string& name) { mesh_.object(name); }

  std::uint32_t vertex(const glm::dvec3& p) { return mesh_.vertex(glm::vec3(p)); }

  void tri(std::uint32_t a, std::uint32_t b, std::uint32_t c) { mesh_.triangle(a, b, c); }

  // Two triangles (a, b, c), (a, c, d) of a planar quad given counter-clockwise.
  void quad(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    const std::uint32_t corners[4] = {a, b, c, d};
    mesh_.face(corners);
  }

  // nu x nv quads over corner + s u + t v, s, t in [0, 1], facing u x v.
  void grid(const glm::dvec3& corner, const glm::dvec3& u, const glm::dvec3& v, int nu, int nv) {
    const std::uint32_t base = static_cast<std::uint32_t>(mesh_.vertex_count());
    for (int j = 0; j <= nv; ++j)
      for (int i = 0; i <= nu; ++i) vertex(corner + u * (double(i) / nu) + v * (double(j) / nv));
    auto at = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (nu + 1) + i); };
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) quad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  }

  // An axis-aligned box, 12 triangles facing outwards.
  void box(const glm::dvec3& lo, const glm::dvec3& hi) {
    std::uint32_t c[8];  // corner k has x = hi.x when bit 0 is set, y bit 1, z bit 2
    for (int k = 0; k < 8; ++k)
      c[k] = vertex({(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z});
    quad(c[0], c[4], c[6], c[2]);  // -x
    quad(c[1], c[3], c[7], c[5]);  // +x
    quad(c[0], c[1], c[5], c[4]);  // -y
    quad(c[2], c[6], c[7], c[3]);  // +y
    quad(c[0], c[2], c[3], c[1]);  // -z
    quad(c[4], c[5], c[7], c[6]);  // +z
  }

  // A UV sphere of shared vertices: two poles and rings - 1 rings of seg vertices;
  // 2 seg (rings - 1) triangles.
  void uv_sphere(const glm::dvec3& centre, double r, int seg, int rings) {
    const double pi = std::numbers::pi;
    const std::uint32_t top = vertex(centre + glm::dvec3(0, r, 0));
    const std::uint32_t first = static_cast<std::uint32_t>(mesh_.vertex_count());
    for (int k = 1; k < rings; ++k) {
      const double theta = pi * k / rings;
      for (int j = 0; j < seg; ++j) {
        const double phi = 2 * pi * j / seg;
        vertex(centre + r * glm::dvec3(std::sin(theta) * std::cos(phi), std::cos(theta),
                                       -std::sin(theta) * std::sin(phi)));
      }
    }
    const std::uint32_t bottom = vertex(centre - glm::dvec3(0, r, 0));
    auto ring = [&](int k, int j) {
      return first + static_cast<std::uint32_t>((k - 1) * seg + (j % seg));
    };
    for (int j = 0; j < seg; ++j) tri(top, ring(1, j), ring(1, j + 1));
    for (int k = 1; k + 1 < rings; ++k)
      for (int j = 0; j < seg; ++j)
        quad(ring(k, j), ring(k + 1, j), ring(k + 1, j + 1), ring(k, j + 1));
    for (int j = 0; j < seg; ++j) tri(bottom, ring(rings - 1, j + 1), ring(rings - 1, j));
  }

  Mesh take() { return std::move(mesh_).finish(); }

 private:
  MeshBuilder mesh_;
};

nlohmann::json vec(double x, double y, double z) {
  return nlohmann::json::array({x, y, z});
}

BuiltinScene room() {
  Shapes m("builtin:room");
  // The room spans x in [-4, 4], y in [0, 3], z in [-5, 5]; surfaces face inwards.
  m.object("floor");
  m.grid({-4, 0, 5}, {8, 0, 0}, {0, 0, -10}, 8, 10);
  m.object("ceiling");
  m.grid({-4, 3, -5}, {8, 0, 0}, {0, 0, 10}, 8, 10);
  m.object("wall_back");
  m.grid({-4, 0, -5}, {8, 0, 0}, {0, 3, 0}, 8, 3);
  m.object("wall_front");
  m.grid({4, 0, 5}, {-8, 0, 0}, {0, 3, 0}, 8, 3);
  m.object("wall_left");
  m.grid({-4, 0, 5}, {0, 0, -10}, {0, 3, 0}, 10, 3);
  m.object("wall_right");
  m.grid({4, 0, -5}, {0, 0, 10}, {0, 3, 0}, 10, 3);
  m.object("table");
  m.box({-1, 0.72, -1.5}, {1, 0.8, -0.5});
  for (double x : {-0.95, 0.87})
    for (double z : {-1.45, -0.63}) m.box({x, 0, z}, {x + 0.08, 0.72, z + 0.08});
  m.object("box");
  m.box({2, 0, -3}, {3, 1, -2});
  m.object("sphere");
  m.uv_sphere({0, 1.15, -1}, 0.35, 24, 16);

  nlohmann::json cam = {{"o0", vec(-2.5, 1.6, 4)},
                        {"o1", vec(2.5, 1.6, 4)},
                        {"a0", vec(0, 0.9, -1)},
                        {"a1", vec(0, 0.9, -1)},
                        {"duration", 4.0},
                        {"up", vec(0, 1, 0)},
                        {"width", 640},
                        {"height", 480},
                        {"fovy_deg", 60.0},
                        {"near", 0.05},
                        {"far", 50.0}};
  return {m.take(), parse_camera(cam, "builtin:room"), nullptr};
}

BuiltinScene spheres(std::uint32_t n) {
  Shapes m("builtin:spheres?n=" + std::to_string(n));
  const std::uint32_t cols = static_cast<std::uint32_t>(std::ceil(std::sqrt(double(n))));
  const std::uint32_t rows = (n + cols - 1) / cols;
  const double spacing = 2.5;
  for (std::uint32_t i = 0; i < n; ++i) {
    const double col = i % cols, row = i / cols;
    const double r = 0.6 + 0.1 * ((i * 7) % 5);  // radii 0.6 .. 1.0, varied by index
    m.object("sphere_" + std::to_string(i));
    m.uv_sphere({(col - (cols - 1) / 2.0) * spacing, 0, (row - (rows - 1) / 2.0) * spacing}, r, 16,
                8);
  }
  const double half = std::max(cols, rows) * spacing / 2;
  nlohmann::json cam = {{"eye", vec(0, 1.1 * half + 2, 1.2 * half + 3)},
                        {"at", vec(0, 0, 0)},
                        {"width", 640},
                        {"height", 480},
                        {"fovy_deg", 60.0},
                        {"near", 0.1},
                        {"far", 4 * half + 20}};
  return {m.take(), parse_camera(cam, "builtin:spheres"), nullptr};
}

BuiltinScene tri() {
  Shapes m("builtin:tri");
  m.object("triangle");
  m.tri(m.vertex({-1, -1, 0}), m.vertex({1, -1, 0}), m.vertex({0, 1, 0}));
  nlohmann::json cam = {{"eye", vec(0, 0, 3)}, {"at", vec(0, 0, 0)}, {"width", 160},
                        {"height", 120},       {"fovy_deg", 50.0},   {"near", 0.1},
                        {"far", 10.0}};
  return {m.take(), parse_camera(cam, "builtin:tri"), nullptr};
}

// builtin:orbit as a glTF document, read by the glTF reader like any file (so the scene
// exercises the animation path): one cube mesh used by four nodes and a ground quad; a
// pivot spinning about +y (LINEAR rotation, keys every second, the last at 360 degrees:
// w goes negative on the way) carries the planet, which spins about its own +y (LINEAR
// rotation) and carries the moon (STEP scale); the comet crosses the scene (CUBICSPLINE
// translation); a perspective camera node "rider" rides on the pivot (--camera gltf). The
// buffer is built from float32 values in a fixed order: deterministic.
class GltfBuffer {
 public:
  // Appends floats (or u16 indices), returns the byte offset.
  std::size_t floats(std::initializer_list<double> values) {
    const std::size_t at = bytes_.size();
    for (double v : values) {
      const auto f = static_cast<float>(v);
      unsigned char b[4];
      std::memcpy(b, &f, 4);  // little-endian hosts, as the reader
      bytes_.insert(bytes_.end(), b, b + 4);
    }
    return at;
  }
  std::size_t u16(std::initializer_list<int> values) {
    const std::size_t at = bytes_.size();
    for (int v : values) {
      bytes_.push_back(static_cast<unsigned char>(v & 0xff));
      bytes_.push_back(static_cast<unsigned char>(v >> 8));
    }
    while (bytes_.size() % 4) bytes_.push_back(0);
    return at;
  }
  std::size_t size() const { return bytes_.size(); }
  std::string data_uri() const {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out = "data:application/octet-stream;base64,";
    for (std::size_t i = 0; i < bytes_.size(); i += 3) {
      const std::uint32_t n = (std::uint32_t{bytes_[i]} << 16) |
                              (i + 1 < bytes_.size() ? std::uint32_t{bytes_[i + 1]} << 8 : 0) |
                              (i + 2 < bytes_.size() ? std::uint32_t{bytes_[i + 2]} : 0);
      out += k[(n >> 18) & 63];
      out += k[(n >> 12) & 63];
      out += i + 1 < bytes_.size() ? k[(n >> 6) & 63] : '=';
      out += i + 2 < bytes_.size() ? k[n & 63] : '=';
    }
    return out;
  }

 private:
  std::vector<unsigned char> bytes_;
};

// The orbit scene's nodes: the ground, the sun, the pivot carrying the planet (with its
// moon) and the rider camera, and the comet.
nlohmann::json orbit_nodes() {
  using nlohmann::json;
  return json::array({
      {{"name", "ground"}, {"mesh", 1}},
      {{"name", "sun"}, {"mesh", 0}, {"translation", {0, 1, 0}}, {"scale", {2, 2, 2}}},
      {{"name", "pivot"}, {"children", {3, 6}}},
      {{"name", "planet"}, {"mesh", 0}, {"translation", {4, 1, 0}}, {"children", {4}}},
      {{"name", "moon"}, {"mesh", 0}, {"translation", {1.2, 0, 0}}, {"scale", {0.3, 0.3, 0.3}}},
      {{"name", "comet"}, {"mesh", 0}, {"translation", {-6, 1.5, -3}}, {"scale", {0.6, 0.6, 0.6}}},
      // Riding on the pivot, looking down at the sun 25 degrees below the horizon.
      {{"name", "rider"},
       {"camera", 0},
       {"translation", {0, 6, 12}},
       {"rotation",
        {std::sin(-25.0 * std::numbers::pi / 360.0), 0, 0,
         std::cos(-25.0 * std::numbers::pi / 360.0)}}},
  });
}

std::string orbit_gltf() {
  using nlohmann::json;
  GltfBuffer buf;
  json views = json::array(), accessors = json::array();
  // One buffer view and one accessor per array.
  auto add = [&](std::size_t offset, std::size_t bytes, int component, std::size_t count,
                 const char* type) {
    views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}});
    accessors.push_back({{"bufferView", views.size() - 1},
                         {"componentType", component},
                         {"count", count},
                         {"type", type}});
    return accessors.size() - 1;
  };
  constexpr int kFloat = 5126, kU16 = 5123;
  const std::size_t cube_pos =
      add(buf.floats({-0.5, -0.5, -0.5, 0.5, -0.5, -0.5, 0.5, 0.5, -0.5, -0.5, 0.5, -0.5,
                      -0.5, -0.5, 0.5,  0.5, -0.5, 0.5,  0.5, 0.5, 0.5,  -0.5, 0.5, 0.5}),
          96, kFloat, 8, "VEC3");
  const std::size_t cube_idx = add(buf.u16({0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                            3, 7, 6, 3, 6, 2, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5}),
                                   72, kU16, 36, "SCALAR");
  const std::size_t ground_pos =
      add(buf.floats({-8, 0, -8, -8, 0, 8, 8, 0, 8, 8, 0, -8}), 48, kFloat, 4, "VEC3");
  const std::size_t ground_idx = add(buf.u16({0, 1, 2, 0, 2, 3}), 12, kU16, 6, "SCALAR");
  const std::size_t times = add(buf.floats({0, 1, 2, 3, 4}), 20, kFloat, 5, "SCALAR");
  // Rotations about +y by the angle a: (0, sin(a / 2), 0, cos(a / 2)).
  auto yrot = [](double deg) {
    const double h = deg * std::numbers::pi / 360.0;
    return std::array<double, 4>{0.0, std::sin(h), 0.0, std::cos(h)};
  };
  auto quats = [&](std::initializer_list<double> degs) {
    std::size_t at = buf.size();
    for (double d : degs) {
      const auto q = yrot(d);
      buf.floats({q[0], q[1], q[2], q[3]});
    }
    return at;
  };
  const std::size_t pivot_rot = add(quats({0, 90, 180, 270, 360}), 80, kFloat, 5, "VEC4");
  const std::size_t spin_rot = add(quats({0, 120, 240, 360, 480}), 80, kFloat, 5, "VEC4");
  const std::size_t moon_scale =
      add(buf.floats({0.3, 0.3, 0.3, 0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.5, 0.5, 0.5, 0.3, 0.3, 0.3}),
          60, kFloat, 5, "VEC3");
  const std::size_t comet_times = add(buf.floats({0, 4}), 8, kFloat, 2, "SCALAR");
  // (in-tangent, value, out-tangent) per key.
  const std::size_t comet_tr = add(buf.floats({0, 0, 0, -6, 1.5, -3, 3, 2, 0,  //
                                               3, -2, 0, 6, 1.5, -3, 0, 0, 0}),
                                   72, kFloat, 6, "VEC3");
  auto mesh_prim = [](std::size_t pos, std::size_t idx) {
    return json{{"attributes", {{"POSITION", pos}}}, {"indices", idx}};
  };
  json doc = {
      {"asset", {{"version", "2.0"}, {"generator", "vkpick builtin:orbit"}}},
      {"scene", 0},
      {"scenes", json::array({{{"nodes", json::array({0, 1, 2, 5})}}})},
      {"nodes", orbit_nodes()},
      {"cameras",
       json::array({{{"name", "rider"},
                     {"type", "perspective"},
                     {"perspective", {{"yfov", 0.9}, {"znear", 0.1}, {"zfar", 100.0}}}}})},
      {"meshes", json::array({{{"name", "cube"},
                               {"primitives", json::array({mesh_prim(cube_pos, cube_idx)})}},
                              {{"name", "ground"},
                               {"primitives", json::array({mesh_prim(ground_pos, ground_idx)})}}})},
      {"animations",
       json::array(
           {{{"name", "orbit"},
             {"samplers",
              json::array({
                  {{"input", times}, {"output", pivot_rot}, {"interpolation", "LINEAR"}},
                  {{"input", times}, {"output", spin_rot}, {"interpolation", "LINEAR"}},
                  {{"input", times}, {"output", moon_scale}, {"interpolation", "STEP"}},
                  {{"input", comet_times}, {"output", comet_tr}, {"interpolation", "CUBICSPLINE"}},
              })},
             {"channels", json::array({
                              {{"sampler", 0}, {"target", {{"node", 2}, {"path", "rotation"}}}},
                              {{"sampler", 1}, {"target", {{"node", 3}, {"path", "rotation"}}}},
                              {{"sampler", 2}, {"target", {{"node", 4}, {"path", "scale"}}}},
                              {{"sampler", 3}, {"target", {{"node", 5}, {"path", "translation"}}}},
                          })}}})},
      {"buffers", json::array({{{"byteLength", buf.size()}, {"uri", buf.data_uri()}}})},
      {"bufferViews", views},
      {"accessors", accessors},
  };
  return doc.dump();
}

BuiltinScene orbit() {
  auto graph = std::make_shared<const SceneGraph>(
      parse_gltf_scene(orbit_gltf(), "builtin:orbit", false, ""));
  nlohmann::json cam = {{"o0", vec(-3, 7, 13)}, {"o1", vec(9, 6, 10)}, {"a0", vec(0, 1, 0)},
                        {"a1", vec(0, 1, 0)},   {"duration", 4.0},     {"up", vec(0, 1, 0)},
                        {"width", 320},         {"height", 240},       {"fovy_deg", 50.0},
                        {"near", 0.1},          {"far", 100.0}};
  // The mesh at rest; front ends take the scene at their time from the graph.
  return {flatten(*graph, rest_pose(*graph)), parse_camera(cam, "builtin:orbit"), graph};
}

std::uint32_t parse_count(std::string_view value, const std::string& name) {
  std::uint64_t v = 0;
  auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (ec != std::errc() || p != value.data() + value.size() || v < 1 || v > kMaxSpheres)
    throw InputError("builtin scene '" + name + "': n must be an integer in 1.." +
                     std::to_string(kMaxSpheres) + ", got '" + std::string(value) + "' (" + kValid +
                     ")");
  return static_cast<std::uint32_t>(v);
}

}  // namespace

bool is_builtin_spec(std::string_view spec) {
  return spec.starts_with(kBuiltinPrefix);
}

BuiltinScene make_builtin(const std::string& full_name) {
  std::string_view name = full_name;
  if (is_builtin_spec(name)) name.remove_prefix(kBuiltinPrefix.size());
  const std::size_t q = name.find('?');
  const std::string_view base = name.substr(0, q);
  const std::string_view query = q == std::string_view::npos ? "" : name.substr(q + 1);
  const std::string shown(name);

  if (base == "spheres") {
    std::uint32_t n = kDefaultSpheres;
    std::string_view rest = query;
    while (q != std::string_view::npos) {
      const std::size_t amp = rest.find('&');
      const std::string_view param = rest.substr(0, amp);
      const std::size_t eq = param.find('=');
      if (eq == std::string_view::npos || param.substr(0, eq) != "n")
        throw InputError("builtin scene '" + shown + "': unknown parameter '" + std::string(param) +
                         "' (" + kValid + ")");
      n = parse_count(param.substr(eq + 1), shown);
      if (amp == std::string_view::npos) break;
      rest.remove_prefix(amp + 1);
    }
    return spheres(n);
  }
  if (base == "room" || base == "tri" || base == "orbit") {
    if (q != std::string_view::npos)
      throw InputError("builtin scene '" + std::string(base) + "' takes no parameters (" + kValid +
                       ")");
    return base == "room" ? room() : base == "tri" ? tri() : orbit();
  }
  throw InputError("unknown builtin scene '" + shown + "' (" + kValid + ")");
}

std::vector<std::string> builtin_names() {
  return {"orbit", "room", "spheres", "tri"};
}

}  // namespace vkpick
