// A small strict Wavefront OBJ reader: exact fan triangulation and errors with line
// numbers, which general-purpose loaders do not promise.
//
// Read: v (x y z, an optional w ignored; x y z r g b colour vertices are accepted and the
// colour ignored), f (v, v/vt, v//vn, v/vt/vn; negative indices count back from the last
// vertex so far; a face of k vertices becomes the k - 2 fan triangles (v0, vi, vi+1)),
// o and g (the first name token; without a name, "default").
// Ignored: vt, vn, vp, s, usemtl, mtllib, l, p, comments from '#', blank lines, CR of CRLF.
// Anything else is an InputError "NAME:LINE: message".
//
// Objects: every triangle gets the object id of the latest o/g name ("default" before
// any). Ids are given in the order objects first receive a triangle, so names that never
// get one (an empty "g default" header) take no id; a repeated name reuses its id.
#ifndef VKPICK_HOST_OBJ_READER_H
#define VKPICK_HOST_OBJ_READER_H

#include <string>
#include <string_view>

#include "core/mesh.h"

namespace vkpick {

// Parses OBJ text; name is used in error messages and as Mesh::source. A text with no
// triangles is an InputError.
Mesh parse_obj(std::string_view text, const std::string& name);

// Reads and parses an OBJ file. Throws InputError when it is missing, unreadable, or
// larger than the host-memory budget (mesh_io.h).
Mesh load_obj(const std::string& path);

}  // namespace vkpick

#endif  // VKPICK_HOST_OBJ_READER_H
