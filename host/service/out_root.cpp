#include "service/out_root.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include "core/errors.h"
#include "service/protocol.h"

namespace vkpick::service {

namespace {

constexpr std::size_t kMaxPath = 1024;
constexpr std::size_t kMaxComponent = 255;

[[noreturn]] void bad_path(std::string_view path, const std::string& why) {
  throw ServiceError(ErrorCode::bad_path, "path '" + std::string(path.substr(0, 200)) + "' " + why);
}

[[noreturn]] void io_error(const std::string& what) {
  throw ServiceError(ErrorCode::io_error, what + ": " + std::strerror(errno));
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
  if (fd_ < 0) throw InputError("--out-root " + dir + ": " + std::strerror(errno) + " (it must be an existing folder)");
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
    const std::string_view part = rel.substr(begin, slash == std::string_view::npos ? rel.npos : slash - begin);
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
    int next = ::openat(dir.get(), parts[i].c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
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
    throw ServiceError(ErrorCode::exists, std::string(rel) + " exists; send \"overwrite\": true to replace it");
  const std::string tmp = "." + name.substr(0, 200) + ".tmp." + std::to_string(::getpid()) + "." +
                          std::to_string(g_tmp_counter.fetch_add(1));
  const int fd = ::openat(dir.get(), tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) io_error("cannot create a temporary file for " + std::string(rel));
  return File(dir.release(), name, tmp, fd, std::string(rel));
}

OutRoot::File::File(int dir_fd, std::string name, std::string tmp, int fd, std::string shown)
    : dir_fd_(dir_fd), fd_(fd), name_(std::move(name)), tmp_(std::move(tmp)), shown_(std::move(shown)) {}

OutRoot::File::File(File&& o) noexcept
    : dir_fd_(o.dir_fd_), fd_(o.fd_), name_(std::move(o.name_)), tmp_(std::move(o.tmp_)),
      shown_(std::move(o.shown_)), committed_(o.committed_) {
  o.dir_fd_ = o.fd_ = -1;
}

OutRoot::File::~File() {
  if (fd_ >= 0) ::close(fd_);
  if (dir_fd_ >= 0) {
    if (!committed_) ::unlinkat(dir_fd_, tmp_.c_str(), 0);
    ::close(dir_fd_);
  }
}

void OutRoot::File::write(const void* data, std::size_t bytes) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = ::write(fd_, p, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) io_error("cannot write " + shown_);
    p += n;
    bytes -= static_cast<std::size_t>(n);
  }
}

void OutRoot::File::commit(bool overwrite) {
  if (::fsync(fd_) != 0) io_error("cannot sync " + shown_);
  ::close(fd_);
  fd_ = -1;
  if (overwrite) {
    // rename replaces a symlink at the target itself, never the file it points to.
    if (::renameat(dir_fd_, tmp_.c_str(), dir_fd_, name_.c_str()) != 0) io_error("cannot move " + shown_ + " into place");
  } else {
    // link fails when the name exists, atomically: no check-then-create race.
    if (::linkat(dir_fd_, tmp_.c_str(), dir_fd_, name_.c_str(), 0) != 0) {
      if (errno == EEXIST)
        throw ServiceError(ErrorCode::exists, shown_ + " exists; send \"overwrite\": true to replace it");
      io_error("cannot move " + shown_ + " into place");
    }
    ::unlinkat(dir_fd_, tmp_.c_str(), 0);
  }
  committed_ = true;
  ::fsync(dir_fd_);
}

}  // namespace vkpick::service
