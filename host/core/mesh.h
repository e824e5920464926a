// A triangle mesh as the host holds it, and its conversions: GPU triangles, a content
// hash, normals, validation, and loading by name (a file or a builtin scene).
#ifndef VKPICK_HOST_MESH_H
#define VKPICK_HOST_MESH_H

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shared/types.h"

namespace vkpick {

// Triangles are numbered from 0 in file order (an OBJ face with k > 3 vertices becomes
// k - 2 consecutive fan triangles). Every triangle belongs to one named object.
struct Mesh {
  std::vector<glm::vec3> vertices;
  std::vector<glm::uvec3> triangles;        // indices into vertices
  std::vector<std::uint32_t> triangle_object;  // per triangle, an index into object_names
  std::vector<std::string> object_names;
  std::string source;                       // where the mesh came from (path or builtin:...)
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

// normalize((v1 - v0) x (v2 - v0)) in float; the zero vector for a zero-area triangle.
glm::vec3 geometric_normal(const Mesh& mesh, std::uint32_t tri);

// Throws InputError unless every vertex is finite, every index is in range, every
// triangle has an object, and there is at least one triangle.
void validate_mesh(const Mesh& mesh);

// Loads "builtin:NAME[?params]" (see builtin_scenes.h) or a mesh file chosen by its
// extension, in any letter case: .obj (obj_reader.h), .ply (ply_reader.h), .stl
// (stl_reader.h), .gltf and .glb (gltf_reader.h); then validates it. Throws InputError.
Mesh load_mesh(const std::string& spec);

}  // namespace vkpick

#endif  // VKPICK_HOST_MESH_H
