#include "scene/mesh.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>

#include "base/errors.h"

namespace vkpick {
namespace {

class Fnv1a64 {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= p[i];
      h_ *= 0x100000001b3ull;
    }
  }
  void u32(std::uint32_t v) {
    const unsigned char b[4] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8),
                                static_cast<unsigned char>(v >> 16),
                                static_cast<unsigned char>(v >> 24)};
    bytes(b, 4);
  }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ull;
};

std::string mesh_name(const Mesh& m) {
  return m.source.empty() ? "mesh" : m.source;
}

}  // namespace

MeshBuilder::MeshBuilder(std::string source) {
  mesh_.source = std::move(source);
}

void MeshBuilder::reserve(std::uint64_t vertices, std::uint64_t triangles) {
  mesh_.vertices.reserve(static_cast<std::size_t>(vertices));
  mesh_.exact.reserve(static_cast<std::size_t>(vertices));
  mesh_.triangles.reserve(static_cast<std::size_t>(triangles));
  mesh_.triangle_object.reserve(static_cast<std::size_t>(triangles));
}

void MeshBuilder::object(std::string_view name) {
  auto [it, added] = object_ids_.try_emplace(std::string(name),
                                             static_cast<std::uint32_t>(mesh_.object_names.size()));
  if (added) mesh_.object_names.emplace_back(name);
  object_ = it->second;
  has_object_ = true;
}

std::uint32_t MeshBuilder::vertex(const glm::vec3& p) {
  return vertex_exact(glm::dvec3(p), p);
}

std::uint32_t MeshBuilder::vertex_exact(const glm::dvec3& p) {
  return vertex_exact(p, glm::vec3(p));
}

std::uint32_t MeshBuilder::vertex_exact(const glm::dvec3& p, const glm::vec3& nearest) {
  mesh_.vertices.push_back(nearest);
  mesh_.exact.push_back(p);
  return static_cast<std::uint32_t>(mesh_.vertices.size() - 1);
}

void MeshBuilder::triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  if (!has_object_) throw std::logic_error("MeshBuilder: a triangle before any object");
  mesh_.triangles.emplace_back(a, b, c);
  mesh_.triangle_object.push_back(object_);
}

void MeshBuilder::face(std::span<const std::uint32_t> corners) {
  for (std::size_t i = 1; i + 1 < corners.size(); ++i)
    triangle(corners[0], corners[i], corners[i + 1]);
}

Mesh MeshBuilder::finish() && {
  validate_mesh(mesh_);
  return std::move(mesh_);
}

std::vector<gpu::Triangle> to_gpu_triangles(const Mesh& mesh) {
  std::vector<gpu::Triangle> out(mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const glm::uvec3& t = mesh.triangles[i];
    const glm::vec3 p0 = mesh.vertices[t.x], p1 = mesh.vertices[t.y], p2 = mesh.vertices[t.z];
    const glm::vec3 c = glm::cross(p1 - p0, p2 - p0);
    const float hittable = (c == glm::vec3(0.0f)) ? 0.0f : 1.0f;
    out[i] = {glm::vec4(p0, hittable), glm::vec4(p1, 0.0f), glm::vec4(p2, 0.0f)};
  }
  return out;
}

std::string mesh_hash(const Mesh& mesh) {
  Fnv1a64 h;
  h.u32(static_cast<std::uint32_t>(mesh.triangles.size()));
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const glm::uvec3& t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k) {
      const glm::vec3& p = mesh.vertices[t[k]];
      h.f32(p.x);
      h.f32(p.y);
      h.f32(p.z);
    }
    h.u32(i < mesh.triangle_object.size() ? mesh.triangle_object[i] : 0u);
  }
  h.u32(static_cast<std::uint32_t>(mesh.object_names.size()));
  for (const std::string& name : mesh.object_names) {
    h.u32(static_cast<std::uint32_t>(name.size()));
    h.bytes(name.data(), name.size());
  }
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  std::uint64_t v = h.value();
  for (int i = 15; i >= 0; --i, v >>= 4) s[i] = digits[v & 0xf];
  return s;
}

Bounds mesh_bounds(const Mesh& mesh) {
  Bounds b{glm::vec3(INFINITY), glm::vec3(-INFINITY)};
  for (const glm::uvec3& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      b.lo = glm::min(b.lo, mesh.vertices[t[k]]);
      b.hi = glm::max(b.hi, mesh.vertices[t[k]]);
    }
  return b;
}

glm::vec3 geometric_normal(const Mesh& mesh, std::uint32_t tri) {
  const glm::uvec3& t = mesh.triangles.at(tri);
  const glm::vec3 p0 = mesh.vertices[t.x], p1 = mesh.vertices[t.y], p2 = mesh.vertices[t.z];
  const glm::vec3 c = glm::cross(p1 - p0, p2 - p0);
  const float len = std::sqrt(glm::dot(c, c));
  if (!(len > 0)) return glm::vec3(0.0f);
  return c / len;
}

void validate_mesh(const Mesh& mesh) {
  const std::string name = mesh_name(mesh);
  if (mesh.triangles.empty()) throw InputError(name + ": no triangles (empty mesh)");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const glm::vec3& v = mesh.vertices[i];
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      throw InputError(name + ": vertex " + std::to_string(i + 1) + " has a non-finite coordinate");
  }
  if (mesh.triangle_object.size() != mesh.triangles.size())
    throw InputError(name + ": " + std::to_string(mesh.triangles.size()) + " triangles but " +
                     std::to_string(mesh.triangle_object.size()) + " object ids");
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const glm::uvec3& t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k)
      if (t[k] >= mesh.vertices.size())
        throw InputError(name + ": triangle " + std::to_string(i) + " uses vertex index " +
                         std::to_string(t[k]) + " of " + std::to_string(mesh.vertices.size()) +
                         " vertices");
    if (mesh.triangle_object[i] >= mesh.object_names.size())
      throw InputError(name + ": triangle " + std::to_string(i) + " has object id " +
                       std::to_string(mesh.triangle_object[i]) + " of " +
                       std::to_string(mesh.object_names.size()));
  }
  if (mesh.triangles.size() > std::size_t{INT32_MAX})
    throw InputError(name + ": more than 2^31 - 1 triangles");
}

}  // namespace vkpick
