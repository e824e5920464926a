#include "load/load_mesh.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "base/errors.h"
#include "load/builtin_scenes.h"
#include "load/mesh_readers.h"

namespace vkpick {
namespace {

std::string lower_extension(const std::string& spec) {
  std::string ext = std::filesystem::path(spec).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

bool is_gltf_path(const std::string& spec) {
  if (is_builtin_spec(spec)) return false;
  const std::string ext = lower_extension(spec);
  return ext == ".gltf" || ext == ".glb";
}

Mesh load_mesh(const std::string& spec) {
  // Every reader and builtin scene returns its mesh through MeshBuilder::finish, which
  // has validated it.
  if (is_builtin_spec(spec)) {
    BuiltinScene scene = make_builtin(spec);
    if (scene.graph && !scene.graph->animations.empty())
      throw InputError(
          spec +
          " is animated; it is read animated where a time is given "
          "(vkpick pick, frames, select, cast --time), or at rest with --animation none");
    return std::move(scene.mesh);
  }
  const std::string ext = lower_extension(spec);
  if (ext == ".obj") return load_obj(spec);
  if (ext == ".ply") return load_ply(spec);
  if (ext == ".stl") return load_stl(spec);
  if (ext == ".gltf" || ext == ".glb") return load_gltf(spec);
  throw InputError(
      "'" + spec + "': " +
      (ext.empty() ? std::string("no file extension") : "unsupported mesh format '" + ext + "'") +
      " (supported: .obj, .ply, .stl, .gltf, .glb files, builtin:NAME)");
}

}  // namespace vkpick
