// The only folder the service writes to (--out-root), and files created inside it safely.
//
// A client names a relative path. It is refused (bad_path) when it is empty, absolute,
// has an empty, "." or ".." component, or is absurdly long. Folders on the way are opened
// one at a time with O_NOFOLLOW from the root's descriptor, and created when missing, so
// no symlink (planted before or during the request) leads outside the root. The file is
// an AtomicFile in the last folder: a temporary name created with O_EXCL, linked into
// place (refusing an existing file) or renamed over it with "overwrite".
#ifndef VKPICK_SERVICE_OUT_ROOT_H
#define VKPICK_SERVICE_OUT_ROOT_H

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "io/atomic_file.h"

namespace vkpick::service {

class OutRoot {
 public:
  // Opens the folder; InputError when it is not an existing folder.
  explicit OutRoot(const std::string& dir);
  ~OutRoot();
  OutRoot(const OutRoot&) = delete;
  OutRoot& operator=(const OutRoot&) = delete;

  const std::string& dir() const { return dir_; }

  // The components of a client's relative path; ServiceError(bad_path) when refused.
  static std::vector<std::string> split(std::string_view relative);

  // A file being written; destroyed uncommitted, it leaves nothing behind.
  class File {
   public:
    ~File();
    File(File&& other) noexcept;
    File(const File&) = delete;
    File& operator=(const File&) = delete;
    File& operator=(File&&) = delete;
    // ServiceError(io_error) on failure.
    void write(const void* data, std::size_t bytes);
    // Syncs and moves the file into place. ServiceError(exists) when it exists and
    // overwrite is false; io_error on other failures.
    void commit(bool overwrite);

   private:
    friend class OutRoot;
    File(std::unique_ptr<AtomicFile> file, std::string shown);
    std::unique_ptr<AtomicFile> file_;
    std::string shown_;
  };

  // Starts a file at the relative path, creating missing folders. ServiceError(bad_path)
  // for refused paths and paths through symlinks or non-folders, exists when the file
  // exists and overwrite is false (checked again, atomically, by commit), io_error
  // otherwise.
  File create(std::string_view relative, bool overwrite) const;

 private:
  std::string dir_;
  int fd_ = -1;
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_OUT_ROOT_H
