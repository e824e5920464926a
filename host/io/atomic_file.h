// Files that appear complete or not at all, the one implementation every writer uses (NPY
// hits, PNG pictures, the frames manifest, the service's --out-root files): bytes go to a
// temporary name in the target's folder, which is flushed, fsynced and moved into place on
// commit; a file destroyed before commit removes its temporary.
//
// Two ways to name the target:
//   - a path: the temporary is PATH.tmp.PID (truncated if a stale one is there), renamed
//     over PATH;
//   - an open folder and a name in it (OutRoot, which walked the folders itself): the
//     temporary is the caller's name, created with O_EXCL | O_NOFOLLOW; commit renames it
//     over NAME or links it to NAME refusing an existing file, then syncs the folder.
#ifndef VKPICK_HOST_ATOMIC_FILE_H
#define VKPICK_HOST_ATOMIC_FILE_H

#include <cstdio>
#include <span>
#include <string>
#include <string_view>

#include "base/errors.h"

namespace vkpick {

// An AtomicFile step that failed, and the errno it failed with. what() names the
// temporary (or, for move, both names) as the path-based writers report it.
struct AtomicFileError : RuntimeFailure {
  enum class Step {
    create,  // the temporary file could not be made
    write,   // writing, flushing or closing it failed
    sync,    // fsync failed
    move,    // renaming or linking it into place failed
    exists,  // commit without replace: the target exists
  };
  AtomicFileError(Step step, int error, const std::string& what)
      : RuntimeFailure(what), step(step), error(error) {}
  Step step;
  int error;  // errno
};

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  // Takes ownership of dir_fd (an open folder); name and tmp_name are names in it.
  AtomicFile(int dir_fd, std::string name, std::string tmp_name);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(std::span<const unsigned char> bytes);
  void write(std::string_view text);
  // replace = false links the file into place, failing with Step::exists when the target
  // exists (atomically: no check-then-create race).
  void commit(bool replace = true);

  const std::string& path() const { return name_; }

 private:
  [[noreturn]] void fail(AtomicFileError::Step step) const;

  int dir_fd_;  // AT_FDCWD for a path
  bool owns_dir_;
  std::string name_, tmp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

void write_file_atomically(const std::string& path, std::string_view content);

// Whether `name` is a temporary file of the path scheme (BASE.tmp.PID), and the PID if so.
bool is_temporary_name(const std::string& name, long* pid = nullptr);

}  // namespace vkpick

#endif  // VKPICK_HOST_ATOMIC_FILE_H
