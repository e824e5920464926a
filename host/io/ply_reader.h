// A small strict PLY reader (ASCII, binary little and big endian), written here because
// the formats' edge cases (hostile element counts, lists, endianness) must give clear
// errors rather than crashes or huge allocations, and it is fuzzed (tests/fuzz/).
//
// Read: the header (ply; format ascii|binary_little_endian|binary_big_endian 1.0; comment
// and obj_info lines; element NAME COUNT; property TYPE NAME; property list CTYPE ITYPE
// NAME; end_header), with types char/int8 uchar/uint8 short/int16 ushort/uint16 int/int32
// uint/uint32 float/float32 double/float64. The "vertex" element needs scalar properties
// x, y, z (any numeric type; others are skipped); the "face" element needs a list
// "vertex_indices" (or "vertex_index") of an integer type. Other elements and properties
// are read and skipped. ASCII bodies hold one element per line.
//
// Triangles: faces in file order, a face of k >= 3 vertices becoming the k - 2 fan
// triangles (v0, vi, vi+1), i = 1 .. k-2, as OBJ faces are. All triangles belong to one
// object, "default".
//
// Refused with an InputError naming the file (and the header line, body line or face):
// anything malformed, element counts the remaining bytes cannot hold (checked before
// anything is allocated), meshes over the host-memory budget, non-finite or out-of-float-
// range coordinates, negative or out-of-range indices, faces of fewer than 3 vertices, and
// bytes after the last element.
#ifndef VKPICK_HOST_PLY_READER_H
#define VKPICK_HOST_PLY_READER_H

#include <string>
#include <string_view>

#include "core/mesh.h"

namespace vkpick {

// Parses PLY bytes; name is used in error messages and as Mesh::source.
Mesh parse_ply(std::string_view bytes, const std::string& name);

// Reads and parses a PLY file. Throws InputError.
Mesh load_ply(const std::string& path);

}  // namespace vkpick

#endif  // VKPICK_HOST_PLY_READER_H
