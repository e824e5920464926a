// A mesh by its spec: "builtin:NAME[?params]" (load/builtin_scenes.h) or a mesh file, whose
// reader (load/mesh_readers.h) is chosen by the file's extension.
#ifndef VKPICK_HOST_LOAD_LOAD_MESH_H
#define VKPICK_HOST_LOAD_LOAD_MESH_H

#include <string>

#include "scene/mesh.h"

namespace vkpick {

// Loads "builtin:NAME[?params]" or a mesh file chosen by its extension, in any letter case:
// .obj, .ply, .stl, .gltf and .glb; validated (see MeshBuilder::finish). Throws InputError.
// A glTF file with animations (or an animated builtin scene) is refused: it is read with
// open_scene (load/open_scene.h), which chooses the animation and the time.
Mesh load_mesh(const std::string& spec);

// Whether a mesh spec is a glTF file (.gltf or .glb, any letter case).
bool is_gltf_path(const std::string& spec);

}  // namespace vkpick

#endif  // VKPICK_HOST_LOAD_LOAD_MESH_H
