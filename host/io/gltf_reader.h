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
#ifndef VKPICK_HOST_GLTF_READER_H
#define VKPICK_HOST_GLTF_READER_H

#include <string>
#include <string_view>

#include "core/mesh.h"

namespace vkpick {

// Parses glTF JSON (binary = false) or a GLB container (binary = true). External buffer
// files are read relative to base_dir; with an empty base_dir any external file is an
// error (what the fuzz target uses). name is used in messages and as Mesh::source.
Mesh parse_gltf(std::string_view bytes, const std::string& name, bool binary,
                const std::string& base_dir);

// Reads a .gltf or .glb file (binary when the file starts with the GLB magic "glTF").
Mesh load_gltf(const std::string& path);

}  // namespace vkpick

#endif  // VKPICK_HOST_GLTF_READER_H
