// What `vkpick info` reports of a mesh (counts, objects, bounds, zero-area triangles, the
// content hash, the camera used without --camera), computed once for every front end: the
// CLI prints it, the Python package's Scene.info() returns it.
#ifndef VKPICK_HOST_REQUESTS_MESH_INFO_H
#define VKPICK_HOST_REQUESTS_MESH_INFO_H

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "scene/camera.h"
#include "scene/mesh.h"

namespace vkpick {

// The camera a mesh is cast with when none is given: a builtin scene's own (`builtin`),
// else default_camera(mesh) as a camera file; null, with the reason, for a mesh too large
// for a camera in float.
struct InfoCamera {
  nlohmann::json camera;  // camera_to_json, or null
  std::string none_reason;
};
InfoCamera info_camera(const Mesh& mesh, const std::optional<CameraSpec>& builtin);

// {"mesh", "triangles", "vertices", "objects": [{"id", "name", "triangles"}],
//  "bounds": {"min", "max"}, "zero_area_triangles", "hash", "default_camera"}, and
// "origin" [x, y, z] when the scene origin is not (0, 0, 0) (bounds are then world
// coordinates, origin + the stored floats in double; the hash is of the stored floats).
nlohmann::json mesh_info_json(const Mesh& mesh, const InfoCamera& camera);

// The same facts as lines of text ("triangles: N", ...), for --format text.
std::string mesh_info_text(const Mesh& mesh, const InfoCamera& camera);

}  // namespace vkpick

#endif  // VKPICK_HOST_REQUESTS_MESH_INFO_H
