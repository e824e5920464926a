#include "core/builtin_scenes.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string_view>

#include "core/errors.h"

namespace vkpick {
namespace {

constexpr std::uint32_t kMaxSpheres = 100000;
constexpr std::uint32_t kDefaultSpheres = 1000;
constexpr const char* kValid =
    "valid: room, spheres?n=N (N in 1..100000, default 1000), tri";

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

nlohmann::json vec(double x, double y, double z) { return nlohmann::json::array({x, y, z}); }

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

  nlohmann::json cam = {{"o0", vec(-2.5, 1.6, 4)}, {"o1", vec(2.5, 1.6, 4)},
                        {"a0", vec(0, 0.9, -1)},   {"a1", vec(0, 0.9, -1)},
                        {"duration", 4.0},         {"up", vec(0, 1, 0)},
                        {"width", 640},            {"height", 480},
                        {"fovy_deg", 60.0},        {"near", 0.05},
                        {"far", 50.0}};
  return {m.take(), parse_camera(cam, "builtin:room")};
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
    m.uv_sphere({(col - (cols - 1) / 2.0) * spacing, 0, (row - (rows - 1) / 2.0) * spacing}, r,
                16, 8);
  }
  const double half = std::max(cols, rows) * spacing / 2;
  nlohmann::json cam = {{"eye", vec(0, 1.1 * half + 2, 1.2 * half + 3)},
                        {"at", vec(0, 0, 0)},
                        {"width", 640},
                        {"height", 480},
                        {"fovy_deg", 60.0},
                        {"near", 0.1},
                        {"far", 4 * half + 20}};
  return {m.take(), parse_camera(cam, "builtin:spheres")};
}

BuiltinScene tri() {
  Shapes m("builtin:tri");
  m.object("triangle");
  m.tri(m.vertex({-1, -1, 0}), m.vertex({1, -1, 0}), m.vertex({0, 1, 0}));
  nlohmann::json cam = {{"eye", vec(0, 0, 3)}, {"at", vec(0, 0, 0)}, {"width", 160},
                        {"height", 120},       {"fovy_deg", 50.0},  {"near", 0.1},
                        {"far", 10.0}};
  return {m.take(), parse_camera(cam, "builtin:tri")};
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

bool is_builtin_spec(std::string_view spec) { return spec.starts_with(kBuiltinPrefix); }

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
        throw InputError("builtin scene '" + shown + "': unknown parameter '" +
                         std::string(param) + "' (" + kValid + ")");
      n = parse_count(param.substr(eq + 1), shown);
      if (amp == std::string_view::npos) break;
      rest.remove_prefix(amp + 1);
    }
    return spheres(n);
  }
  if (base == "room" || base == "tri") {
    if (q != std::string_view::npos)
      throw InputError("builtin scene '" + std::string(base) + "' takes no parameters (" +
                       kValid + ")");
    return base == "room" ? room() : tri();
  }
  throw InputError("unknown builtin scene '" + shown + "' (" + kValid + ")");
}

std::vector<std::string> builtin_names() { return {"room", "spheres", "tri"}; }

}  // namespace vkpick
