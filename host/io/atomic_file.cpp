#include "io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

namespace vkpick {

namespace {
constexpr std::string_view kTmpInfix = ".tmp.";
}  // namespace

AtomicFile::AtomicFile(std::string path)
    : dir_fd_(AT_FDCWD), owns_dir_(false), name_(std::move(path)) {
  tmp_ = name_ + std::string(kTmpInfix) + std::to_string(::getpid());
  const int fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) fail(AtomicFileError::Step::create);
  file_ = ::fdopen(fd, "wb");
  if (!file_) {
    const int err = errno;
    ::close(fd);
    errno = err;
    fail(AtomicFileError::Step::create);
  }
}

AtomicFile::AtomicFile(int dir_fd, std::string name, std::string tmp_name)
    : dir_fd_(dir_fd), owns_dir_(true), name_(std::move(name)), tmp_(std::move(tmp_name)) {
  const int fd =
      ::openat(dir_fd_, tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    ::close(dir_fd_);
    errno = err;
    fail(AtomicFileError::Step::create);
  }
  file_ = ::fdopen(fd, "wb");
  if (!file_) {
    const int err = errno;
    ::close(fd);
    ::unlinkat(dir_fd_, tmp_.c_str(), 0);
    ::close(dir_fd_);
    errno = err;
    fail(AtomicFileError::Step::create);
  }
}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_) ::unlinkat(dir_fd_, tmp_.c_str(), 0);
  if (owns_dir_) ::close(dir_fd_);
}

void AtomicFile::fail(AtomicFileError::Step step) const {
  const int err = errno;
  const std::string why = std::strerror(err);
  if (step == AtomicFileError::Step::move || step == AtomicFileError::Step::exists)
    throw AtomicFileError(step, err, "cannot rename " + tmp_ + " to " + name_ + ": " + why);
  throw AtomicFileError(step, err, "cannot write " + tmp_ + ": " + why);
}

void AtomicFile::write(std::span<const unsigned char> bytes) {
  if (!file_) throw std::logic_error("AtomicFile: write after commit");
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    fail(AtomicFileError::Step::write);
}

void AtomicFile::write(std::string_view text) {
  write(std::span(reinterpret_cast<const unsigned char*>(text.data()), text.size()));
}

void AtomicFile::commit(bool replace) {
  if (!file_) throw std::logic_error("AtomicFile: committed twice");
  if (std::fflush(file_) != 0) fail(AtomicFileError::Step::write);
  if (::fsync(::fileno(file_)) != 0) fail(AtomicFileError::Step::sync);
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!closed) fail(AtomicFileError::Step::write);
  if (replace) {
    // rename replaces a symlink at the target itself, never the file it points to.
    if (::renameat(dir_fd_, tmp_.c_str(), dir_fd_, name_.c_str()) != 0)
      fail(AtomicFileError::Step::move);
  } else {
    if (::linkat(dir_fd_, tmp_.c_str(), dir_fd_, name_.c_str(), 0) != 0)
      fail(errno == EEXIST ? AtomicFileError::Step::exists : AtomicFileError::Step::move);
    ::unlinkat(dir_fd_, tmp_.c_str(), 0);
  }
  committed_ = true;
  if (owns_dir_) ::fsync(dir_fd_);
}

void write_file_atomically(const std::string& path, std::string_view content) {
  AtomicFile f(path);
  f.write(content);
  f.commit();
}

bool is_temporary_name(const std::string& name, long* pid) {
  const auto at = name.rfind(kTmpInfix);
  if (at == std::string::npos || at == 0) return false;
  const char* b = name.data() + at + kTmpInfix.size();
  const char* e = name.data() + name.size();
  long value = 0;
  auto [p, ec] = std::from_chars(b, e, value);
  if (ec != std::errc() || p != e || b == e || value <= 0) return false;
  if (pid) *pid = value;
  return true;
}

}  // namespace vkpick
