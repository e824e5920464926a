#include "io/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

#include "core/errors.h"

namespace vkpick {

namespace {
std::string errno_text() { return std::strerror(errno); }
constexpr std::string_view kTmpInfix = ".tmp.";
}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  tmp_ = path_ + std::string(kTmpInfix) + std::to_string(::getpid());
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) throw RuntimeFailure("cannot write " + tmp_ + ": " + errno_text());
}

AtomicFile::~AtomicFile() {
  if (file_) {
    std::fclose(file_);
    std::remove(tmp_.c_str());
  }
}

void AtomicFile::write(std::span<const unsigned char> bytes) {
  if (!file_) throw std::logic_error("AtomicFile: write after commit");
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    throw RuntimeFailure("cannot write " + tmp_ + ": " + errno_text());
}

void AtomicFile::write(std::string_view text) {
  write(std::span(reinterpret_cast<const unsigned char*>(text.data()), text.size()));
}

void AtomicFile::commit() {
  if (!file_) throw std::logic_error("AtomicFile: committed twice");
  if (std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0)
    throw RuntimeFailure("cannot write " + tmp_ + ": " + errno_text());
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!closed) {
    const std::string why = errno_text();
    std::remove(tmp_.c_str());
    throw RuntimeFailure("cannot write " + tmp_ + ": " + why);
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const std::string why = errno_text();
    std::remove(tmp_.c_str());
    throw RuntimeFailure("cannot rename " + tmp_ + " to " + path_ + ": " + why);
  }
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
