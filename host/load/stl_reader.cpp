#include "load/mesh_readers.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "base/errors.h"
#include "load/mesh_io.h"

namespace vkpick {
namespace {

constexpr std::size_t kHeaderBytes = 84;  // 80-byte header + u32 triangle count
constexpr std::size_t kFacetBytes = 50;   // normal, 3 vertices (12 floats), u16 attribute

float le_f32(const char* p) {
  return std::bit_cast<float>(le_u32(p));
}

Mesh parse_binary(std::string_view bytes, const std::string& name, std::uint64_t count) {
  MeshBuilder mesh(name);
  // Unshared vertices are numbered 3i..3i+2 in 32 bits.
  if (3 * count > UINT32_MAX)
    throw InputError(name + ": " + std::to_string(count) + " triangles; at most " +
                     std::to_string(UINT32_MAX / 3) + " fit (32-bit vertex indices)");
  check_host_memory(name, 3 * count, count);
  mesh.reserve(3 * count, count);
  mesh.object("default");
  for (std::uint64_t i = 0; i < count; ++i) {
    const char* f = bytes.data() + kHeaderBytes + i * kFacetBytes + 12;  // skip the normal
    for (int k = 0; k < 3; ++k) {
      const glm::vec3 v(le_f32(f + 12 * k), le_f32(f + 12 * k + 4), le_f32(f + 12 * k + 8));
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        throw InputError(name + ": triangle " + std::to_string(i) + " has a non-finite coordinate");
      mesh.vertex(v);
    }
    const auto b = static_cast<std::uint32_t>(3 * i);
    mesh.triangle(b, b + 1, b + 2);
  }
  return std::move(mesh).finish();
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

class AsciiParser {
 public:
  AsciiParser(std::string_view text, const std::string& name)
      : text_(text), name_(name), mesh_(name) {}

  Mesh run() {
    // Every facet takes well over 64 bytes of text, which bounds what a file can hold.
    check_host_memory(name_, 3 * (text_.size() / 64 + 1), text_.size() / 64 + 1);
    for (;;) {
      std::string_view tok = next();
      if (tok.empty()) break;
      if (tok != "solid") fail("expected 'solid', got " + quoted_token(tok));
      solid();
    }
    return std::move(mesh_).finish();
  }

 private:
  [[noreturn]] void fail(const std::string& msg) const {
    throw InputError(name_ + ":" + std::to_string(line_) + ": " + msg);
  }

  // The next whitespace-separated token, counting lines; empty at the end.
  std::string_view next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  // The rest of the current line, trimmed (a solid's name may contain spaces).
  std::string_view rest_of_line() {
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    std::string_view s = text_.substr(pos_, end - pos_);
    pos_ = end;
    while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
    while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
    return s;
  }

  void expect(std::string_view word) {
    const std::string_view tok = next();
    if (tok != word)
      fail("expected '" + std::string(word) + "', got " +
           (tok.empty() ? std::string("the end of the file") : quoted_token(tok)));
  }

  // A number in double that is finite as a float.
  double number() {
    std::string_view tok = next();
    if (tok.empty()) fail("expected a number, got the end of the file");
    const char* b = tok.data();
    const char* e = b + tok.size();
    if (*b == '+') ++b;
    double d = 0;
    auto [p, ec] = std::from_chars(b, e, d);
    if (ec != std::errc() || p != e) fail("bad number " + quoted_token(tok));
    if (!std::isfinite(d) || std::fabs(d) > static_cast<double>(std::numeric_limits<float>::max()))
      fail("coordinate " + quoted_token(tok) + " is not a finite float");
    return d;
  }

  void solid() {
    std::string name(rest_of_line());
    if (name.empty()) name = "default";
    mesh_.object(name);  // numbered even when the solid has no facets
    for (;;) {
      const std::string_view tok = next();
      if (tok == "endsolid") {
        rest_of_line();  // the name is repeated here by most writers, not checked
        return;
      }
      if (tok != "facet")
        fail("expected 'facet' or 'endsolid', got " +
             (tok.empty() ? std::string("the end of the file") : quoted_token(tok)));
      expect("normal");
      for (int i = 0; i < 3; ++i) number();
      expect("outer");
      expect("loop");
      if (mesh_.vertex_count() > UINT32_MAX - 3) fail("too many vertices for 32-bit indices");
      std::uint32_t corner[3];
      for (std::uint32_t& c : corner) {
        expect("vertex");
        const double x = number(), y = number(), z = number();
        c = mesh_.vertex_exact(glm::dvec3(x, y, z));
      }
      expect("endloop");
      expect("endfacet");
      mesh_.triangle(corner[0], corner[1], corner[2]);
    }
  }

  std::string_view text_;
  const std::string& name_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  MeshBuilder mesh_;
};

bool starts_with_solid(std::string_view bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && is_space(bytes[i])) ++i;
  return bytes.substr(i, 5) == "solid" && (i + 5 == bytes.size() || is_space(bytes[i + 5]));
}

}  // namespace

Mesh parse_stl(std::string_view bytes, const std::string& name) {
  if (bytes.size() >= kHeaderBytes) {
    const std::uint64_t count = le_u32(bytes.data() + 80);
    const std::uint64_t expected = kHeaderBytes + count * kFacetBytes;
    if (expected == bytes.size()) return parse_binary(bytes, name, count);
    if (!starts_with_solid(bytes))
      throw InputError(name + ": binary STL header claims " + std::to_string(count) +
                       " triangles (" + format_bytes(expected) + "), but the file has " +
                       format_bytes(bytes.size()) + ", room for " +
                       std::to_string((bytes.size() - kHeaderBytes) / kFacetBytes) + " triangles");
  } else if (!starts_with_solid(bytes)) {
    throw InputError(name + ": not an STL file (" + std::to_string(bytes.size()) +
                     " bytes: too short for binary STL, and no 'solid' for ASCII STL)");
  }
  return AsciiParser(bytes, name).run();
}

Mesh load_stl(const std::string& path) {
  return parse_stl(read_mesh_file(path), path);
}

}  // namespace vkpick
