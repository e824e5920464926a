// Scenes the project generates itself, each with a default camera, for demos, tests and
// benchmarks without data files:
//   room           a furnished room (floor, ceiling, four walls, table, box, sphere),
//                  about 1,300 triangles; an animated camera panning across it, 640x480
//   spheres?n=N    N UV spheres (shared vertices, 224 triangles each) on a square grid in
//                  the y = 0 plane, each its own object "sphere_<i>"; n = 1..100000,
//                  default 1000 (224,000 triangles); a static camera over the grid
//   tri            one triangle (-1,-1,0), (1,-1,0), (0,1,0) seen from (0,0,3), 160x120
//   orbit          an animated scene, made as an in-memory glTF document and read by the
//                  glTF reader (so it takes the animation path of any file): a ground
//                  quad and a sun (static), a planet orbiting the sun and spinning, its
//                  moon (a STEP scale), a comet (a CUBICSPLINE translation), 50 triangles,
//                  objects ground, sun, planet, moon, comet; animation "orbit", 4 s; an
//                  animated camera file (320x240) and a glTF camera node "rider" on the
//                  orbit's pivot (--camera gltf). The mesh is the rest pose; `graph` the scene.
// Every scene is deterministic: the same name gives the same bytes.
#ifndef VKPICK_HOST_LOAD_BUILTIN_SCENES_H
#define VKPICK_HOST_LOAD_BUILTIN_SCENES_H

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "scene/camera.h"
#include "scene/mesh.h"
#include "scene/scene_graph.h"

namespace vkpick {

struct BuiltinScene {
  Mesh mesh;
  CameraSpec camera;
  // The scene graph of a scene made as a glTF document (orbit), null for the others.
  std::shared_ptr<const SceneGraph> graph = nullptr;
};

// The prefix that makes a mesh spec a builtin scene rather than a file path.
inline constexpr std::string_view kBuiltinPrefix = "builtin:";

// Whether a mesh spec names a builtin scene ("builtin:NAME[?params]").
bool is_builtin_spec(std::string_view spec);

// name is "orbit", "room", "tri" or "spheres[?n=N]", with or without the "builtin:" prefix.
// Unknown names or bad parameters throw InputError listing the valid ones.
BuiltinScene make_builtin(const std::string& name);

// The scene names, without parameters: "orbit", "room", "spheres", "tri".
std::vector<std::string> builtin_names();

}  // namespace vkpick

#endif  // VKPICK_HOST_LOAD_BUILTIN_SCENES_H
