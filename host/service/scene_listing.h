// The mesh files under --scene-root that a reload (PUT /v1/scene) may load, for the viewer's
// scene chooser (GET /v1/scenes, docs/service.md).
#ifndef VKPICK_HOST_SERVICE_SCENE_LISTING_H
#define VKPICK_HOST_SERVICE_SCENE_LISTING_H

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace vkpick::service {

struct SceneListing {
  std::vector<std::string> files;  // relative to the root, '/'-separated, in sorted walk order
  bool truncated = false;          // a cap cut the walk short
};

struct SceneListingCaps {
  std::size_t max_files = 1000;      // files listed
  int max_depth = 8;                 // folders below the root
  std::size_t max_entries = 100000;  // directory entries looked at, mesh or not
};

// The files under `root` whose extension names a mesh format (.obj, .ply, .stl, .gltf, .glb,
// any letter case), walked folder by folder in name order. Names starting with '.' are
// skipped; a symbolic link is listed only when it resolves to a regular file inside the
// root (the rule reloads follow), and a linked folder is never entered. Unreadable
// folders are skipped. Throws std::filesystem::filesystem_error when the root itself
// cannot be resolved.
SceneListing list_scene_files(const std::filesystem::path& root, const SceneListingCaps& caps = {});

// {"scene_root", "scenes", "truncated"}: GET /v1/scenes's answer for --scene-root `root`.
nlohmann::json scene_listing_json(const std::string& root);

}  // namespace vkpick::service

#endif  // VKPICK_HOST_SERVICE_SCENE_LISTING_H
