// A small strict STL reader (binary and ASCII), fuzzed (tests/fuzz/). STL has no shared
// vertices: triangle i gets vertices 3i, 3i+1, 3i+2 in file order; the stored facet normal
// is ignored (the geometric normal comes from the vertex order, as for every format).
//
// Which kind: a file whose size is exactly 84 + 50 * (the u32 count at byte 80) is binary,
// even when it starts with "solid" (many binary writers put that in the 80-byte header);
// otherwise a file starting with "solid" is ASCII; anything else is a binary STL whose
// size does not match its count, an error saying both sizes. A count that the file cannot
// hold is refused before anything is allocated.
//
// ASCII: `solid [name]`, then facets `facet normal nx ny nz / outer loop / vertex x y z`
// (three) `/ endloop / endfacet`, then `endsolid [name]`; several solids may follow each
// other. Each solid is an object named by its name ("default" when it has none; a
// repeated name reuses its id). Binary STL has one object, "default"; the attribute bytes
// are ignored.
#ifndef VKPICK_HOST_STL_READER_H
#define VKPICK_HOST_STL_READER_H

#include <string>
#include <string_view>

#include "core/mesh.h"

namespace vkpick {

// Parses STL bytes; name is used in error messages and as Mesh::source.
Mesh parse_stl(std::string_view bytes, const std::string& name);

// Reads and parses an STL file. Throws InputError.
Mesh load_stl(const std::string& path);

}  // namespace vkpick

#endif  // VKPICK_HOST_STL_READER_H
