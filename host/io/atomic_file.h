// Files that appear complete or not at all: bytes go to a temporary name in the same
// folder (PATH.tmp.PID, the scheme npy::HitsWriter uses too), which is flushed, fsynced
// and renamed over PATH on commit; a writer destroyed before commit removes it.
#ifndef VKPICK_HOST_ATOMIC_FILE_H
#define VKPICK_HOST_ATOMIC_FILE_H

#include <cstdio>
#include <filesystem>
#include <span>
#include <string>

namespace vkpick {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);  // RuntimeFailure when the file cannot be made
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void write(std::span<const unsigned char> bytes);
  void write(std::string_view text);
  void commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
};

void write_file_atomically(const std::string& path, std::string_view content);

// Whether `name` is a temporary file of this scheme (BASE.tmp.PID), and the PID if so.
bool is_temporary_name(const std::string& name, long* pid = nullptr);

}  // namespace vkpick

#endif  // VKPICK_HOST_ATOMIC_FILE_H
