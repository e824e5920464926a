// What every mesh file reader shares: reading the file whole, and the host-memory budget
// that a mesh must fit before its arrays are allocated.
#ifndef VKPICK_HOST_MESH_IO_H
#define VKPICK_HOST_MESH_IO_H

#include <cstdint>
#include <string>

namespace vkpick {

// Host bytes a loaded mesh costs per vertex and per triangle: the Mesh arrays plus the
// gpu::Triangle copy the casters upload (an upper bound, used to refuse early).
inline constexpr std::uint64_t kHostBytesPerVertex = 12;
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

// "12.3 MiB"-style size for messages.
std::string format_bytes(std::uint64_t bytes);

}  // namespace vkpick

#endif  // VKPICK_HOST_MESH_IO_H
