#include "io/atomic_file.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "test_support.h"

namespace vkpick {
namespace {

namespace fs = std::filesystem;

std::string contents(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

int open_dir(const std::string& dir) {
  return ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
}

TEST(AtomicFile, PathAppearsOnlyOnCommit) {
  test::TempFile old("out.txt", "old");
  {
    AtomicFile f(old.path());
    f.write("new ");
    f.write("text");
    EXPECT_EQ(contents(old.path()), "old");  // the bytes are in PATH.tmp.PID so far
    EXPECT_TRUE(fs::exists(old.path() + ".tmp." + std::to_string(::getpid())));
    f.commit();
  }
  EXPECT_EQ(contents(old.path()), "new text");
  EXPECT_EQ(std::distance(fs::directory_iterator(old.dir()), fs::directory_iterator()), 1);
  {
    AtomicFile f(old.path());
    f.write("dropped");
  }  // destroyed uncommitted: the old file stays, no temporary is left
  EXPECT_EQ(contents(old.path()), "new text");
  EXPECT_EQ(std::distance(fs::directory_iterator(old.dir()), fs::directory_iterator()), 1);
}

TEST(AtomicFile, FailuresNameTheStep) {
  try {
    AtomicFile f("/nonexistent-vkpick-dir/x.npy");
    ADD_FAILURE() << "created";
  } catch (const AtomicFileError& e) {
    EXPECT_EQ(e.step, AtomicFileError::Step::create);
    EXPECT_EQ(e.error, ENOENT);
    EXPECT_EQ(std::string(e.what()).rfind("cannot write /nonexistent-vkpick-dir/x.npy.tmp.", 0),
              0u);
  }
}

TEST(AtomicFile, InAFolderLinksWithoutReplacingOrRenamesOver) {
  test::TempFile existing("taken.npy", "first");
  {
    AtomicFile f(open_dir(existing.dir()), "taken.npy", ".taken.tmp");
    f.write("second");
    try {
      f.commit(/*replace=*/false);
      ADD_FAILURE() << "replaced an existing file";
    } catch (const AtomicFileError& e) {
      EXPECT_EQ(e.step, AtomicFileError::Step::exists);
    }
  }
  EXPECT_EQ(contents(existing.path()), "first");
  EXPECT_FALSE(fs::exists(fs::path(existing.dir()) / ".taken.tmp"));
  {
    AtomicFile f(open_dir(existing.dir()), "free.npy", ".free.tmp");
    f.write("linked");
    f.commit(/*replace=*/false);
  }
  EXPECT_EQ(contents(fs::path(existing.dir()) / "free.npy"), "linked");
  {
    AtomicFile f(open_dir(existing.dir()), "taken.npy", ".taken.tmp");
    f.write("replaced");
    f.commit(/*replace=*/true);
  }
  EXPECT_EQ(contents(existing.path()), "replaced");
  EXPECT_EQ(std::distance(fs::directory_iterator(existing.dir()), fs::directory_iterator()), 2);
  // The temporary is created exclusively: a name already there is not reused.
  std::ofstream(fs::path(existing.dir()) / ".busy.tmp") << "someone's";
  try {
    AtomicFile f(open_dir(existing.dir()), "busy.npy", ".busy.tmp");
    ADD_FAILURE() << "reused a temporary name";
  } catch (const AtomicFileError& e) {
    EXPECT_EQ(e.step, AtomicFileError::Step::create);
    EXPECT_EQ(e.error, EEXIST);
  }
  EXPECT_EQ(contents(fs::path(existing.dir()) / ".busy.tmp"), "someone's");
}

}  // namespace
}  // namespace vkpick
