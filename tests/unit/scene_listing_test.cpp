// GET /v1/scenes's listing of --scene-root (service/scene_listing.h): mesh files only, in
// name order, links only when they stay inside the root, and the caps.
#include "service/scene_listing.h"

#include <gtest/gtest.h>

#include <fstream>

#include "test_support.h"

namespace vkpick::test {
namespace {

namespace fs = std::filesystem;
using service::list_scene_files;
using service::SceneListingCaps;
using Files = std::vector<std::string>;

void touch(const fs::path& p) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << "x";
}

TEST(SceneListing, MeshFilesInNameOrderWithoutHiddenOnes) {
  TempFile scratch("outside.obj", "x");  // a folder holding a mesh beside the root
  const fs::path root = fs::path(scratch.dir()) / "root";
  for (const char* name : {"b.obj", "a.PLY", "notes.txt", "z.glb", "sub/c.stl", "sub/deep/d.gltf",
                           ".hidden.obj", ".git/e.obj", "sub/f.obj.bak"})
    touch(root / name);
  fs::create_directories(root / "empty");
  EXPECT_EQ(list_scene_files(root).files,
            (Files{"a.PLY", "b.obj", "sub/c.stl", "sub/deep/d.gltf", "z.glb"}));
  EXPECT_FALSE(list_scene_files(root).truncated);
  // The root given with a trailing separator or through "." lists the same.
  EXPECT_EQ(list_scene_files(root / "sub" / "..").files, list_scene_files(root).files);
}

TEST(SceneListing, LinksOnlyInsideTheRootAndFoldersNeverFollowed) {
  TempFile scratch("outside.obj", "x");
  const fs::path dir(scratch.dir());
  const fs::path root = dir / "root";
  touch(root / "real.obj");
  touch(dir / "elsewhere" / "far.obj");
  fs::create_symlink(root / "real.obj", root / "inside-link.obj");
  fs::create_symlink(dir / "outside.obj", root / "outside-link.obj");
  fs::create_symlink("../outside.obj", root / "relative-out.obj");
  fs::create_symlink(root / "missing.obj", root / "dangling.obj");
  fs::create_symlink(dir / "elsewhere", root / "linked-folder");
  fs::create_symlink(root, root / "loop");
  EXPECT_EQ(list_scene_files(root).files, (Files{"inside-link.obj", "real.obj"}));
}

TEST(SceneListing, CapsOnCountDepthAndEntries) {
  TempFile scratch("x.txt", "x");
  const fs::path root = fs::path(scratch.dir()) / "root";
  for (const char* name : {"1.obj", "2.obj", "3.obj", "a/4.obj", "a/b/5.obj", "a/b/c/6.obj"})
    touch(root / name);
  SceneListingCaps caps;
  caps.max_files = 2;
  auto l = list_scene_files(root, caps);
  EXPECT_EQ(l.files, (Files{"1.obj", "2.obj"}));
  EXPECT_TRUE(l.truncated);
  caps.max_files = 6;
  l = list_scene_files(root, caps);
  EXPECT_EQ(l.files.size(), 6u);
  EXPECT_FALSE(l.truncated);
  caps.max_depth = 1;  // the root and one folder below it
  EXPECT_EQ(list_scene_files(root, caps).files, (Files{"1.obj", "2.obj", "3.obj", "a/4.obj"}));
  caps.max_depth = 0;
  EXPECT_EQ(list_scene_files(root, caps).files, (Files{"1.obj", "2.obj", "3.obj"}));
  caps = {};
  caps.max_entries = 3;  // the root's four entries are past it before any is listed
  l = list_scene_files(root, caps);
  EXPECT_TRUE(l.files.empty());
  EXPECT_TRUE(l.truncated);
}

TEST(SceneListing, AMissingRootThrows) {
  EXPECT_THROW(list_scene_files("/nonexistent-vkpick-scene-root"), fs::filesystem_error);
}

}  // namespace
}  // namespace vkpick::test
