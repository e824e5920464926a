// glTF 2.0 read as a scene description (scene/scene_graph.h) rather than a triangle soup:
// the node hierarchy with rest transforms, the meshes the scene's nodes use (local space),
// cameras and animations. load/gltf_reader.cpp parses with tinygltf and checks everything
// (the rules of mesh_readers.h, "glTF"), and also:
//   - skins (a scene node with "skin") and morph targets (a used primitive with "targets")
//     are refused, since vkpick does not evaluate them and the bind pose is not what the
//     file shows;
//   - every animation is read and checked: channels target translation, rotation or scale
//     of a node in range that has no "matrix" ("weights" is refused); a channel without a
//     target node is ignored, as the specification says; samplers are LINEAR, STEP or
//     CUBICSPLINE with float scalar key times, finite and strictly increasing, and float
//     VEC3 (translation, scale) or VEC4 (rotation) values, finite, one per key (three for
//     CUBICSPLINE); normalized integer rotations are refused.
// Messages name the file, the node, the animation, channel, sampler and key.
#ifndef VKPICK_HOST_LOAD_GLTF_SCENE_H
#define VKPICK_HOST_LOAD_GLTF_SCENE_H

#include <string>
#include <string_view>

#include "scene/scene_graph.h"

namespace vkpick {

// As parse_gltf (load/mesh_readers.h), which is flatten(parse_gltf_scene(...), rest pose).
SceneGraph parse_gltf_scene(std::string_view bytes, const std::string& name, bool binary,
                            const std::string& base_dir);

// Reads a .gltf or .glb file as parse_gltf_scene.
SceneGraph load_gltf_scene(const std::string& path);

}  // namespace vkpick

#endif  // VKPICK_HOST_LOAD_GLTF_SCENE_H
