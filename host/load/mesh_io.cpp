#include "load/mesh_io.h"

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "base/errors.h"

namespace vkpick {

std::uint64_t host_memory_budget() {
  std::uint64_t budget = UINT64_MAX;
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page = sysconf(_SC_PAGESIZE);
  if (pages > 0 && page > 0)
    budget = static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page);
  if (const char* env = std::getenv("VKPICK_HOST_MEMORY_LIMIT"); env && *env) {
    std::uint64_t limit = 0;
    const char* end = env + std::strlen(env);
    auto [p, ec] = std::from_chars(env, end, limit);
    if (ec != std::errc() || p != end)
      throw InputError(std::string("VKPICK_HOST_MEMORY_LIMIT='") + env + "' is not a byte count");
    if (limit < budget) budget = limit;
  }
  return budget;
}

std::string quoted_token(std::string_view s) {
  return "'" + printable(s.substr(0, 40)) + (s.size() > 40 ? "...'" : "'");
}

std::string format_bytes(std::uint64_t bytes) {
  char buf[64];
  const double b = static_cast<double>(bytes);
  if (bytes >= (std::uint64_t{1} << 30))
    std::snprintf(buf, sizeof buf, "%.1f GiB", b / (1024.0 * 1024.0 * 1024.0));
  else if (bytes >= (std::uint64_t{1} << 20))
    std::snprintf(buf, sizeof buf, "%.1f MiB", b / (1024.0 * 1024.0));
  else
    std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(bytes));
  return buf;
}

void check_host_memory(const std::string& name, std::uint64_t vertices, std::uint64_t triangles,
                       std::uint64_t budget) {
  const std::uint64_t v = sat_mul(vertices, kHostBytesPerVertex);
  const std::uint64_t t = sat_mul(triangles, kHostBytesPerTriangle);
  const std::uint64_t need = sat_add(v, t);
  if (need <= budget) return;
  const std::uint64_t fit = budget > v ? (budget - v) / kHostBytesPerTriangle : 0;
  throw InputError(name + ": the mesh (" + std::to_string(vertices) + " vertices, " +
                   std::to_string(triangles) + " triangles) needs " + format_bytes(need) +
                   " of host memory; " + format_bytes(budget) + " is available, room for " +
                   std::to_string(fit) + " triangles");
}

std::string read_mesh_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError("cannot open mesh '" + path + "': no such file");
  if (fs::is_directory(path, ec))
    throw InputError("cannot open mesh '" + path + "': it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open mesh '" + path + "': " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 0) throw InputError("cannot read mesh '" + path + "'");
  const std::uint64_t budget = host_memory_budget();
  if (static_cast<std::uint64_t>(size) > budget)
    throw InputError("mesh '" + path + "' is " + format_bytes(static_cast<std::uint64_t>(size)) +
                     "; " + format_bytes(budget) + " of host memory is available");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (size > 0) in.read(bytes.data(), size);
  if (!in) throw InputError("cannot read mesh '" + path + "'");
  return bytes;
}

}  // namespace vkpick
