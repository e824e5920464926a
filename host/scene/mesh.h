// A triangle mesh as the host holds it, the builder every reader and builtin scene makes
// one with, and its conversions: GPU triangles, a content hash, normals, validation. A mesh
// is loaded by its spec (a file or a builtin scene) on the loading side: load/load_mesh.h.
#ifndef VKPICK_HOST_SCENE_MESH_H
#define VKPICK_HOST_SCENE_MESH_H

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <glm/glm.hpp>

#include "shared/types.h"

namespace vkpick {

// Triangles are numbered from 0 in file order (an OBJ face with k > 3 vertices becomes
// k - 2 consecutive fan triangles). Every triangle belongs to one named object.
//
// Positions are read in double (`exact`) and stored as float offsets from the scene
// origin (`origin`, in double): a vertex's world position is origin + vertices[i]. A mesh
// as a reader returns it has origin (0, 0, 0) and its floats are the positions rounded to
// float; place_mesh chooses the origin (docs/conventions.md, "Scene origin") and drops
// `exact`.
struct Mesh {
  std::vector<glm::vec3> vertices;             // float offsets from origin
  std::vector<glm::uvec3> triangles;           // indices into vertices
  std::vector<std::uint32_t> triangle_object;  // per triangle, an index into object_names
  std::vector<std::string> object_names;
  std::string source;  // where the mesh came from (path or builtin:...)
  glm::dvec3 origin{0.0};
  std::vector<glm::dvec3> exact;  // the positions as read, until place_mesh
};

// --origin auto|zero|X,Y,Z: how place_mesh chooses a scene's origin. A default-constructed
// choice is zero (the mesh as read, rounded to float).
struct OriginChoice {
  enum class Kind { automatic, zero, given };
  Kind kind = Kind::zero;
  glm::dvec3 value{0.0};  // Kind::given
};

// Parses "auto", "zero" or "X,Y,Z" (three finite numbers); InputError naming the value
// as given under `flag` otherwise.
OriginChoice parse_origin(const std::string& text, const std::string& flag = "--origin");

// The automatic origin of a box (lo, hi) in double: per axis, with the box's largest side
// e (at least 2^-20) and the grid step g = 2^(ceil(log2 e) + kOriginGridBits), the
// centre (lo + hi) / 2 rounded to the nearest multiple of g (halves away from zero). A box
// whose centre is within g / 2 of zero on an axis gets 0 on that axis: a scene near the
// origin has origin (0, 0, 0), and so does a box of one point (lo == hi: no area).
inline constexpr int kOriginGridBits = 6;
glm::dvec3 auto_origin(const glm::dvec3& lo, const glm::dvec3& hi);

// Chooses the mesh's origin (automatic: auto_origin of the box of `exact` over the
// vertices the triangles use) and stores each vertex as float(exact - origin); with origin
// (0, 0, 0) the floats are left as read. Drops `exact`. Throws InputError naming the
// source when an offset is not a finite float.
void place_mesh(Mesh& mesh, const OriginChoice& choice);

// The world position of an offset: origin + p, in double.
inline glm::dvec3 world_position(const Mesh& mesh, const glm::vec3& p) {
  return mesh.origin + glm::dvec3(p);
}

// Builds a Mesh in file order: every reader and builtin scene makes its mesh with one, so
// object numbering, fan triangulation and the final checks are the same for all of them.
// Format-specific checks (coordinates as written, index syntax, 32-bit limits) stay with
// the readers, which know the line or byte to name.
class MeshBuilder {
 public:
  explicit MeshBuilder(std::string source);

  // Capacity for this many vertices and triangles (counts a reader has already checked
  // against the host-memory budget).
  void reserve(std::uint64_t vertices, std::uint64_t triangles);

  // Makes `name` the object of the triangles that follow. A name already used gets
  // its first id back; a new one is numbered next (ids follow first use).
  void object(std::string_view name);

  // Appends a vertex; returns its index. The first form is exact in float; the second
  // reads a position in double, its float the nearest (float(p) unless given: a text
  // reader passes the float it parsed, which is the decimal correctly rounded).
  std::uint32_t vertex(const glm::vec3& p);
  std::uint32_t vertex_exact(const glm::dvec3& p);
  std::uint32_t vertex_exact(const glm::dvec3& p, const glm::vec3& nearest);
  std::size_t vertex_count() const { return mesh_.vertices.size(); }
  std::size_t triangle_count() const { return mesh_.triangles.size(); }

  // Appends a triangle of the current object. Calling it before object() is a bug
  // (std::logic_error).
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c);

  // A polygon as a fan: corners c0..ck-1 give the k - 2 triangles (c0, ci, ci+1), i = 1..k-2,
  // in that order; fewer than 3 corners give none.
  void face(std::span<const std::uint32_t> corners);

  // The mesh, after validate_mesh (which names the source in its errors). Throws InputError.
  Mesh finish() &&;

 private:
  Mesh mesh_;
  std::unordered_map<std::string, std::uint32_t> object_ids_;
  std::uint32_t object_ = 0;
  bool has_object_ = false;
};

// The triangles as the shader reads them, in mesh order. v0.w is 1, or 0 when the float
// cross product (v1 - v0) x (v2 - v0) is exactly the zero vector: such a triangle is never
// hit by any backend. v1.w and v2.w are 0.
std::vector<gpu::Triangle> to_gpu_triangles(const Mesh& mesh);

// A content hash: 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3),
// written as 16 lowercase hex digits, over these bytes, every integer and float
// little-endian:
//   u32 triangle count; per triangle in order: the 9 float32 bit patterns of v0, v1, v2
//   (x, y, z each) and its u32 object id; u32 object count; per object: u32 name length
//   and the name's bytes.
// Vertices no triangle uses and the vertex numbering do not change it.
std::string mesh_hash(const Mesh& mesh);

// The axis-aligned box of the vertices the triangles use (lo = +inf, hi = -inf with no
// triangles).
struct Bounds {
  glm::vec3 lo;
  glm::vec3 hi;
};
Bounds mesh_bounds(const Mesh& mesh);

// normalize((v1 - v0) x (v2 - v0)) in float; the zero vector for a zero-area triangle.
glm::vec3 geometric_normal(const Mesh& mesh, std::uint32_t tri);

// Throws InputError, naming the source, unless there is at least one triangle, every
// vertex is finite, every index is in range, every triangle has an object, and there are
// fewer than 2^31 triangles.
void validate_mesh(const Mesh& mesh);

}  // namespace vkpick

#endif  // VKPICK_HOST_SCENE_MESH_H
