// The mesh readers, one section a format; each parses bytes (name is used in messages and
// as Mesh::source) or reads a file, builds through MeshBuilder (scene/mesh.h), and throws
// InputError naming the file and the line, byte or element. load_mesh (load/load_mesh.h)
// chooses one by the file's extension.
#ifndef VKPICK_HOST_LOAD_MESH_READERS_H
#define VKPICK_HOST_LOAD_MESH_READERS_H

#include <string>
#include <string_view>

#include "scene/mesh.h"

namespace vkpick {

// ---- OBJ --------------------------------------------------------------------
// A small strict Wavefront OBJ reader: exact fan triangulation and errors with line
// numbers, which general-purpose loaders do not promise.
//
// Read: v (x y z, an optional w ignored; x y z r g b colour vertices are accepted and the
// colour ignored), f (v, v/vt, v//vn, v/vt/vn; negative indices count back from the last
// vertex so far; a face of k vertices becomes the k - 2 fan triangles (v0, vi, vi+1)),
// o and g (the first name token; without a name, "default").
// Ignored: vt, vn, vp, s, usemtl, mtllib, l, p, comments from '#', blank lines, CR of CRLF.
// Anything else is an InputError "NAME:LINE: message".
//
// Objects: every triangle gets the object id of the latest o/g name ("default" before
// any). Ids are given in the order objects first receive a triangle, so names that never
// get one (an empty "g default" header) take no id; a repeated name reuses its id.

// Parses OBJ text; name is used in error messages and as Mesh::source. A text with no
// triangles is an InputError.
Mesh parse_obj(std::string_view text, const std::string& name);

// Reads and parses an OBJ file. Throws InputError when it is missing, unreadable, or
// larger than the host-memory budget (mesh_io.h).
Mesh load_obj(const std::string& path);

// ---- PLY --------------------------------------------------------------------
// A small strict PLY reader (ASCII, binary little and big endian), written here because
// the formats' edge cases (hostile element counts, lists, endianness) must give clear
// errors rather than crashes or huge allocations, and it is fuzzed (tests/fuzz/).
//
// Read: the header (ply; format ascii|binary_little_endian|binary_big_endian 1.0; comment
// and obj_info lines; element NAME COUNT; property TYPE NAME; property list CTYPE ITYPE
// NAME; end_header), with types char/int8 uchar/uint8 short/int16 ushort/uint16 int/int32
// uint/uint32 float/float32 double/float64. The "vertex" element needs scalar properties
// x, y, z (any numeric type; others are skipped); the "face" element needs a list
// "vertex_indices" (or "vertex_index") of an integer type. Other elements and properties
// are read and skipped. ASCII bodies hold one element per line.
//
// Triangles: faces in file order, a face of k >= 3 vertices becoming the k - 2 fan
// triangles (v0, vi, vi+1), i = 1 .. k-2, as OBJ faces are. All triangles belong to one
// object, "default".
//
// Refused with an InputError naming the file (and the header line, body line or face):
// anything malformed, element counts the remaining bytes cannot hold (checked before
// anything is allocated), meshes over the host-memory budget, non-finite or out-of-float-
// range coordinates, negative or out-of-range indices, faces of fewer than 3 vertices, and
// bytes after the last element.

// Parses PLY bytes; name is used in error messages and as Mesh::source.
Mesh parse_ply(std::string_view bytes, const std::string& name);

// Reads and parses a PLY file. Throws InputError.
Mesh load_ply(const std::string& path);

// ---- STL --------------------------------------------------------------------
// A small strict STL reader (binary and ASCII), fuzzed (tests/fuzz/). STL has no shared
// vertices: triangle i gets vertices 3i, 3i+1, 3i+2 in file order; the stored facet normal
// is ignored (the geometric normal comes from the vertex order, as for every format).
//
// Which kind: a file whose size is exactly 84 + 50 * (the u32 count at byte 80) is binary,
// even when it starts with "solid" (many binary writers put that in the 80-byte header);
// otherwise a file starting with "solid" is ASCII; anything else is a binary STL whose
// size does not match its count, an error saying both sizes. A count that the file cannot
// hold is refused before anything is allocated.
//
// ASCII: `solid [name]`, then facets `facet normal nx ny nz / outer loop / vertex x y z`
// (three) `/ endloop / endfacet`, then `endsolid [name]`; several solids may follow each
// other. Each solid is an object named by its name ("default" when it has none; a
// repeated name reuses its id). Binary STL has one object, "default"; the attribute bytes
// are ignored.

// Parses STL bytes; name is used in error messages and as Mesh::source.
Mesh parse_stl(std::string_view bytes, const std::string& name);

// Reads and parses an STL file. Throws InputError.
Mesh load_stl(const std::string& path);

// ---- glTF -------------------------------------------------------------------
// glTF 2.0 input (.gltf with external or data-URI buffers, and .glb), parsed by tinygltf
// (Debian's libtinygltf-dev); this file walks the scene and reads the accessors itself,
// checking every index and byte range, because tinygltf leaves accessor bounds to callers.
//
// What is read: the scene `scene` names (scene 0 when none is named; with no scenes at
// all, every node that is no node's child, in index order). Its nodes are visited depth
// first, pre-order, in the order of the scene's `nodes` and each node's `children`. Each
// node with a mesh contributes, per primitive in order, the primitive's triangles in
// accessor order (indexed: indices 3i, 3i+1, 3i+2; not indexed: positions 3i .. 3i+2),
// with positions transformed by the node's world matrix (the product of `matrix` or
// T * R * S down from the root, in double precision, rounded to float at the end).
// Primitives of mode POINTS or LINE* are skipped (they have no area); TRIANGLE_STRIP and
// TRIANGLE_FAN, sparse accessors, and non-float POSITION accessors are refused.
//
// Objects: each node with a mesh is an object named by the node's name, else its mesh's
// name, else "node N" (a repeated name reuses its id).
//
// Refused (InputError naming the file): what tinygltf rejects, any extensionsRequired,
// JSON nested deeper than 64 levels, nodes reached twice (cycles, or a node with two
// parents), out-of-range indices of any kind, accessors reaching past their buffer view
// or buffer, and scenes whose instanced triangle total exceeds the host-memory budget
// (counted before allocating).

// The file is read as a scene graph (load/gltf_scene.h: also skins, morph targets and
// animations are checked there) and flattened in its rest pose (scene/scene_graph.h).

// Parses glTF JSON (binary = false) or a GLB container (binary = true). External buffer
// files are read relative to base_dir; with an empty base_dir any external file is an
// error (what the fuzz target uses). name is used in messages and as Mesh::source. The
// rest pose, also of a file with animations.
Mesh parse_gltf(std::string_view bytes, const std::string& name, bool binary,
                const std::string& base_dir);

// Reads a .gltf or .glb file (binary when the file starts with the GLB magic "glTF"). A
// file with animations is refused (its scene depends on the time: open_scene in
// load/open_scene.h reads it, with the animation chosen).
Mesh load_gltf(const std::string& path);

}  // namespace vkpick

#endif  // VKPICK_HOST_LOAD_MESH_READERS_H
