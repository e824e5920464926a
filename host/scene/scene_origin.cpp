// The scene origin (scene/mesh.h, docs/conventions.md "Scene origin"): --origin's values,
// the automatic rule, and the placing of a mesh's double positions as float offsets.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "base/errors.h"
#include "base/json_text.h"
#include "scene/mesh.h"

namespace vkpick {
namespace {

// One finite number, the whole of `tok` (a leading '+' allowed).
bool parse_number(std::string_view tok, double& out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const char* e = tok.data() + tok.size();
  const auto [p, ec] = std::from_chars(tok.data(), e, out);
  return ec == std::errc() && p == e && std::isfinite(out);
}

}  // namespace

OriginChoice parse_origin(const std::string& text, const std::string& flag) {
  if (text == "auto") return {OriginChoice::Kind::automatic, glm::dvec3(0.0)};
  if (text == "zero") return {};
  glm::dvec3 v(0.0);
  std::string_view rest = text;
  for (int i = 0; i < 3; ++i) {
    const std::size_t comma = i < 2 ? rest.find(',') : std::string_view::npos;
    if (i < 2 && comma == std::string_view::npos) break;
    if (!parse_number(rest.substr(0, comma), v[i]))
      throw InputError(flag + " " + printable(text) +
                       ": expected auto, zero or X,Y,Z (three finite numbers)");
    if (i == 2) return {OriginChoice::Kind::given, v};
    rest.remove_prefix(comma + 1);
  }
  throw InputError(flag + " " + printable(text) +
                   ": expected auto, zero or X,Y,Z (three finite numbers)");
}

glm::dvec3 auto_origin(const glm::dvec3& lo, const glm::dvec3& hi) {
  const glm::dvec3 side = hi - lo;
  // One point has no area to resolve.
  if (side == glm::dvec3(0.0)) return glm::dvec3(0.0);
  const double e = std::max({side.x, side.y, side.z, std::ldexp(1.0, -20)});
  int exp = 0;
  const double m = std::frexp(e, &exp);  // e = m 2^exp, m in [0.5, 1)
  const int ceil_log2 = m == 0.5 ? exp - 1 : exp;
  const double g = std::ldexp(1.0, ceil_log2 + kOriginGridBits);
  glm::dvec3 o(0.0);
  for (int i = 0; i < 3; ++i) o[i] = g * std::round((lo[i] + hi[i]) / 2.0 / g);
  return o;
}

void place_mesh(Mesh& mesh, const OriginChoice& choice) {
  // The positions in double: as read, or (a mesh already placed) origin + offset.
  std::vector<glm::dvec3> world = std::move(mesh.exact);
  mesh.exact = {};
  if (world.size() != mesh.vertices.size()) {
    world.resize(mesh.vertices.size());
    for (std::size_t i = 0; i < world.size(); ++i)
      world[i] = world_position(mesh, mesh.vertices[i]);
  }
  glm::dvec3 origin(0.0);
  if (choice.kind == OriginChoice::Kind::given) {
    origin = choice.value;
  } else if (choice.kind == OriginChoice::Kind::automatic && !mesh.triangles.empty()) {
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (const glm::uvec3& t : mesh.triangles)
      for (int k = 0; k < 3; ++k)
        if (t[k] < world.size()) {
          lo = glm::min(lo, world[t[k]]);
          hi = glm::max(hi, world[t[k]]);
        }
    if (std::isfinite(lo.x + lo.y + lo.z + hi.x + hi.y + hi.z)) origin = auto_origin(lo, hi);
  }
  if (origin == mesh.origin && mesh.origin == glm::dvec3(0.0)) return;  // the floats as read
  for (std::size_t i = 0; i < world.size(); ++i) {
    const glm::vec3 v(world[i] - origin);
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      throw InputError((mesh.source.empty() ? std::string("mesh") : mesh.source) + ": vertex " +
                       std::to_string(i + 1) + " is not a finite float offset from the origin (" +
                       shortest_text(origin.x) + ", " + shortest_text(origin.y) + ", " +
                       shortest_text(origin.z) + ")");
    mesh.vertices[i] = v;
  }
  mesh.origin = origin;
}

}  // namespace vkpick
