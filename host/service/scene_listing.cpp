#include "service/scene_listing.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <system_error>

namespace vkpick::service {

namespace fs = std::filesystem;

namespace {

bool is_mesh_name(const fs::path& name) {
  std::string ext = name.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  constexpr std::array<const char*, 5> kExtensions = {".obj", ".ply", ".stl", ".gltf", ".glb"};
  return std::any_of(kExtensions.begin(), kExtensions.end(),
                     [&](const char* e) { return ext == e; });
}

bool inside(const fs::path& root, const fs::path& full) {
  const auto [end, _] = std::mismatch(root.begin(), root.end(), full.begin(), full.end());
  return end == root.end();
}

struct Walk {
  const fs::path& root;
  const SceneListingCaps& caps;
  SceneListing& out;
  std::size_t entries = 0;

  // Lists `rel` (a folder under the root, "" for the root); false once a cap is reached.
  bool folder(const fs::path& rel, int depth) {
    std::error_code ec;
    fs::directory_iterator it(root / rel, fs::directory_options::skip_permission_denied, ec);
    if (ec) return true;
    std::vector<fs::directory_entry> children;
    for (; it != fs::directory_iterator(); it.increment(ec)) {
      if (ec) break;
      if (++entries > caps.max_entries) return stop();
      children.push_back(*it);
    }
    std::sort(children.begin(), children.end(), [](const auto& a, const auto& b) {
      return a.path().filename() < b.path().filename();
    });
    for (const fs::directory_entry& child : children) {
      const fs::path name = child.path().filename();
      if (name.string().front() == '.') continue;
      const fs::file_status st = child.symlink_status(ec);
      if (ec) continue;
      if (fs::is_directory(st)) {
        if (depth < caps.max_depth && !folder(rel / name, depth + 1)) return false;
        continue;
      }
      if (!is_mesh_name(name)) continue;
      if (fs::is_symlink(st)) {
        const fs::path target = fs::canonical(child.path(), ec);
        if (ec || !inside(root, target) || !fs::is_regular_file(target, ec)) continue;
      } else if (!fs::is_regular_file(st)) {
        continue;
      }
      if (out.files.size() == caps.max_files) return stop();
      out.files.push_back((rel / name).generic_string());
    }
    return true;
  }

  bool stop() {
    out.truncated = true;
    return false;
  }
};

}  // namespace

SceneListing list_scene_files(const fs::path& root, const SceneListingCaps& caps) {
  const fs::path real = fs::canonical(root);
  SceneListing out;
  Walk{real, caps, out}.folder("", 0);
  return out;
}

nlohmann::json scene_listing_json(const std::string& root) {
  const SceneListing l = list_scene_files(root);
  return {{"scene_root", root}, {"scenes", l.files}, {"truncated", l.truncated}};
}

}  // namespace vkpick::service
