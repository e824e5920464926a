// What every mesh file reader shares: reading the file whole, the host-memory budget that
// a mesh must fit before its arrays are allocated, and the small helpers of parsing
// (tokens, quoting for messages, little-endian words, saturating counts).
#ifndef VKPICK_HOST_LOAD_MESH_IO_H
#define VKPICK_HOST_LOAD_MESH_IO_H

#include <cstdint>
#include <string>
#include <string_view>

namespace vkpick {

// Host bytes a loaded mesh costs per vertex and per triangle: the Mesh arrays plus the
// gpu::Triangle copy the casters upload (an upper bound, for refusing early).
// A vertex: its float offset and, while the mesh is read, its position in double.
inline constexpr std::uint64_t kHostBytesPerVertex = 12 + 24;
inline constexpr std::uint64_t kHostBytesPerTriangle = 12 + 4 + 48;

// Physical memory of this machine in bytes (sysconf); the budget meshes are checked
// against. VKPICK_HOST_MEMORY_LIMIT (bytes) lowers it, so tests can ask for too much.
std::uint64_t host_memory_budget();

// Throws InputError when a mesh of this many vertices and triangles would not fit in
// budget bytes of host memory, saying how large it is and how many triangles fit.
void check_host_memory(const std::string& name, std::uint64_t vertices, std::uint64_t triangles,
                       std::uint64_t budget = host_memory_budget());

// Reads a whole mesh file. Throws InputError when it is missing, a directory,
// unreadable, or larger than the host-memory budget (checked before reading).
std::string read_mesh_file(const std::string& path);

// Blanks of the text formats (OBJ, ASCII PLY): white space other than a newline.
inline bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

// Splits off the next blank-separated token of a line; empty at the end of the line.
inline std::string_view next_token(std::string_view& rest) {
  std::size_t i = 0;
  while (i < rest.size() && is_blank(rest[i])) ++i;
  std::size_t j = i;
  while (j < rest.size() && !is_blank(rest[j])) ++j;
  std::string_view tok = rest.substr(i, j - i);
  rest.remove_prefix(j);
  return tok;
}

// A token of a file for messages: its first 40 bytes quoted, escaped by printable()
// (base/errors.h: invalid UTF-8 and control bytes as \xNN), and "..." when there were more.
std::string quoted_token(std::string_view s);

// The little-endian u32 at p (binary STL, GLB headers).
inline std::uint32_t le_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

// Saturating arithmetic for counts read from untrusted headers (which may be near 2^64).
inline std::uint64_t sat_add(std::uint64_t a, std::uint64_t b) {
  return a > UINT64_MAX - b ? UINT64_MAX : a + b;
}
inline std::uint64_t sat_mul(std::uint64_t a, std::uint64_t b) {
  return (b != 0 && a > UINT64_MAX / b) ? UINT64_MAX : a * b;
}

// "12.3 MiB"-style size for messages.
std::string format_bytes(std::uint64_t bytes);

}  // namespace vkpick

#endif  // VKPICK_HOST_LOAD_MESH_IO_H
