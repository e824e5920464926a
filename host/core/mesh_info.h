// What `vkpick info` reports of a mesh (counts, objects, bounds, zero-area triangles, the
// content hash), computed once for every front end: the CLI prints it, the Python
// package's Scene.info() returns it.
#ifndef VKPICK_HOST_MESH_INFO_H
#define VKPICK_HOST_MESH_INFO_H

#include <string>

#include <nlohmann/json.hpp>

#include "core/mesh.h"

namespace vkpick {

// {"mesh", "triangles", "vertices", "objects": [{"id", "name", "triangles"}],
//  "bounds": {"min", "max"}, "zero_area_triangles", "hash"}
nlohmann::json mesh_info_json(const Mesh& mesh);

// The same facts as lines of text ("triangles: N", ...), for --format text.
std::string mesh_info_text(const Mesh& mesh);

}  // namespace vkpick

#endif  // VKPICK_HOST_MESH_INFO_H
