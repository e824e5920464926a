#include "service/out_root.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "base/errors.h"
#include "service/protocol.h"

namespace vkpick::service {

namespace {

constexpr std::size_t kMaxPath = 1024;
constexpr std::size_t kMaxComponent = 255;

[[noreturn]] void bad_path(std::string_view path, const std::string& why) {
  throw ServiceError(ErrorCode::bad_path, "path '" + std::string(path.substr(0, 200)) + "' " + why);
}

[[noreturn]] void io_error(const std::string& what, int error = errno) {
  throw ServiceError(ErrorCode::io_error, what + ": " + std::strerror(error));
}

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  void reset(int fd = -1) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }
  int get() const { return fd_; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

std::atomic<unsigned> g_tmp_counter{0};

}  // namespace

OutRoot::OutRoot(const std::string& dir) : dir_(dir) {
  fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd_ < 0)
    throw InputError("--out-root " + dir + ": " + std::strerror(errno) +
                     " (it must be an existing folder)");
}

OutRoot::~OutRoot() {
  if (fd_ >= 0) ::close(fd_);
}

std::vector<std::string> OutRoot::split(std::string_view rel) {
  if (rel.empty()) bad_path(rel, "is empty");
  if (rel.size() > kMaxPath) bad_path(rel, "is longer than " + std::to_string(kMaxPath) + " bytes");
  if (rel.front() == '/') bad_path(rel, "is absolute; give a path relative to --out-root");
  if (rel.find('\0') != std::string_view::npos) bad_path(rel, "contains a NUL byte");
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (true) {
    const std::size_t slash = rel.find('/', begin);
    const std::string_view part =
        rel.substr(begin, slash == std::string_view::npos ? rel.npos : slash - begin);
    if (part.empty()) bad_path(rel, "has an empty component");
    if (part == "." || part == "..") bad_path(rel, "has a '" + std::string(part) + "' component");
    if (part.size() > kMaxComponent) bad_path(rel, "has a component longer than 255 bytes");
    parts.emplace_back(part);
    if (slash == std::string_view::npos) break;
    begin = slash + 1;
  }
  return parts;
}

OutRoot::File OutRoot::create(std::string_view rel, bool overwrite) const {
  const std::vector<std::string> parts = split(rel);
  // Walk the folders from the root's descriptor, never following a symlink.
  Fd dir(::dup(fd_));
  if (dir.get() < 0) io_error("dup");
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    int next =
        ::openat(dir.get(), parts[i].c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (next < 0 && errno == ENOENT) {
      if (::mkdirat(dir.get(), parts[i].c_str(), 0755) != 0 && errno != EEXIST)
        io_error("cannot create folder " + parts[i]);
      next = ::openat(dir.get(), parts[i].c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    }
    if (next < 0) {
      if (errno == ELOOP || errno == ENOTDIR)
        bad_path(rel, "goes through '" + parts[i] + "', which is a symlink or not a folder");
      io_error("cannot open folder " + parts[i]);
    }
    dir.reset(next);
  }
  const std::string& name = parts.back();
  struct stat st;
  if (!overwrite && ::fstatat(dir.get(), name.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0)
    throw ServiceError(ErrorCode::exists,
                       std::string(rel) + " exists; send \"overwrite\": true to replace it");
  const std::string tmp = "." + name.substr(0, 200) + ".tmp." + std::to_string(::getpid()) + "." +
                          std::to_string(g_tmp_counter.fetch_add(1));
  try {
    return File(std::make_unique<AtomicFile>(dir.release(), name, tmp), std::string(rel));
  } catch (const AtomicFileError& e) {
    io_error("cannot create a temporary file for " + std::string(rel), e.error);
  }
}

OutRoot::File::File(std::unique_ptr<AtomicFile> file, std::string shown)
    : file_(std::move(file)), shown_(std::move(shown)) {}

OutRoot::File::File(File&& o) noexcept = default;
OutRoot::File::~File() = default;

void OutRoot::File::write(const void* data, std::size_t bytes) {
  try {
    file_->write(std::span(static_cast<const unsigned char*>(data), bytes));
  } catch (const AtomicFileError& e) {
    io_error("cannot write " + shown_, e.error);
  }
}

void OutRoot::File::commit(bool overwrite) {
  try {
    file_->commit(overwrite);
  } catch (const AtomicFileError& e) {
    switch (e.step) {
      case AtomicFileError::Step::exists:
        throw ServiceError(ErrorCode::exists,
                           shown_ + " exists; send \"overwrite\": true to replace it");
      case AtomicFileError::Step::sync: io_error("cannot sync " + shown_, e.error);
      case AtomicFileError::Step::move: io_error("cannot move " + shown_ + " into place", e.error);
      case AtomicFileError::Step::create:
      case AtomicFileError::Step::write: io_error("cannot write " + shown_, e.error);
    }
    throw;
  }
}

}  // namespace vkpick::service
