#include "load/mesh_readers.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "base/errors.h"
#include "load/mesh_io.h"

namespace vkpick {
namespace {

class ObjParser {
 public:
  ObjParser(std::string_view text, const std::string& name)
      : text_(text), name_(name), mesh_(name) {}

  Mesh run() {
    std::size_t pos = 0;
    while (pos < text_.size()) {
      std::size_t end = text_.find('\n', pos);
      if (end == std::string_view::npos) end = text_.size();
      ++line_;
      statement(text_.substr(pos, end - pos));
      pos = end + 1;
    }
    return std::move(mesh_).finish();
  }

 private:
  [[noreturn]] void fail(const std::string& msg) const {
    throw InputError(name_ + ":" + std::to_string(line_) + ": " + msg);
  }

  void statement(std::string_view line) {
    if (std::size_t hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    std::string_view rest = line;
    const std::string_view key = next_token(rest);
    if (key.empty()) return;
    if (key == "v") {
      vertex(rest);
    } else if (key == "f") {
      face(rest);
    } else if (key == "o" || key == "g") {
      std::string_view n = next_token(rest);
      set_object(n.empty() ? std::string_view("default") : n);
    } else if (key == "vt" || key == "vn" || key == "vp" || key == "s" || key == "usemtl" ||
               key == "mtllib" || key == "l" || key == "p") {
      // Texture, normal, material and smoothing data do not change what a ray hits.
    } else {
      fail("unsupported or malformed statement " + quoted_token(key));
    }
  }

  // A coordinate in double (`exact`) and as the nearest float, which the reader returns
  // as the stored float when the origin is zero. The double's own rounding to float is
  // that float unless the double lies exactly on a midpoint between two floats, where the
  // text is read as a float again (double rounding could go the other way).
  struct Coordinate {
    double exact;
    float nearest;
  };
  Coordinate coordinate(std::string_view tok) const {
    const char* b = tok.data();
    const char* e = b + tok.size();
    // from_chars takes no leading '+', which some writers emit.
    if (b != e && *b == '+' && b + 1 != e && b[1] != '-' && b[1] != '+') ++b;
    double d = 0;
    auto [pd, ecd] = std::from_chars(b, e, d);
    if (ecd == std::errc() && pd == e && std::isfinite(d) && !is_float_midpoint(d) &&
        (d == 0 || (std::fabs(d) >= std::numeric_limits<float>::min() &&
                    std::fabs(d) <= std::numeric_limits<float>::max())))
      return {d, static_cast<float>(d)};
    const float f = float_coordinate(b, e, tok);
    return {ecd == std::errc() && pd == e && std::isfinite(d) ? d : double(f), f};
  }

  // Whether d is exactly halfway between two adjacent floats (normal range).
  static bool is_float_midpoint(double d) {
    const float f = static_cast<float>(d);
    const float other = std::nextafter(f, static_cast<double>(f) < d ? INFINITY : -INFINITY);
    return (static_cast<double>(f) + static_cast<double>(other)) / 2.0 == d;
  }

  // The text read as a float, with the errors for what is not one.
  float float_coordinate(const char* b, const char* e, std::string_view tok) const {
    float v = 0;
    auto [p, ec] = std::from_chars(b, e, v);
    if (ec == std::errc::result_out_of_range && p == e) {
      // Underflow reads as the nearest float (0 or subnormal); overflow is an error.
      double d = 0;
      auto [pd, ecd] = std::from_chars(b, e, d);
      if (ecd == std::errc() && pd == e && std::fabs(d) < 1.0) return static_cast<float>(d);
      fail("coordinate " + quoted_token(tok) + " is out of float range");
    }
    if (ec != std::errc() || p != e) fail("bad number " + quoted_token(tok));
    if (!std::isfinite(v)) fail("non-finite coordinate " + quoted_token(tok));
    return v;
  }

  void vertex(std::string_view rest) {
    Coordinate c[7];
    int n = 0;
    for (std::string_view tok = next_token(rest); !tok.empty(); tok = next_token(rest)) {
      if (n == 7) fail("too many values on a vertex line");
      c[n++] = coordinate(tok);
    }
    if (n != 3 && n != 4 && n != 6)
      fail("a vertex needs x y z (optionally w, or r g b), got " + std::to_string(n) + " values");
    mesh_.vertex_exact({c[0].exact, c[1].exact, c[2].exact},
                       {c[0].nearest, c[1].nearest, c[2].nearest});
  }

  // One index of a face token, resolved to 0-based; only the vertex index is kept.
  std::int64_t index(std::string_view part, std::string_view tok, std::size_t count,
                     const char* what) const {
    if (part.empty()) fail("face vertex " + quoted_token(tok) + " has an empty " + what + " index");
    std::int64_t i = 0;
    auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), i);
    if (ec != std::errc() || p != part.data() + part.size())
      fail("bad " + std::string(what) + " index " + quoted_token(part) + " in face vertex " +
           quoted_token(tok));
    if (i == 0) fail("face index 0 in " + quoted_token(tok) + " (OBJ indices start at 1)");
    if (count == SIZE_MAX) return 0;  // a vt or vn index: checked for form only
    const std::int64_t n = static_cast<std::int64_t>(count);
    const std::int64_t r = i > 0 ? i - 1 : n + i;
    if (r < 0 || r >= n)
      fail("face index " + std::to_string(i) + " is out of range (" + std::to_string(count) +
           " vertices so far)");
    return r;
  }

  std::uint32_t face_vertex(std::string_view tok) const {
    std::string_view parts[3];
    int n = 0;
    std::size_t start = 0;
    for (;;) {
      std::size_t slash = tok.find('/', start);
      if (n == 3) fail("face vertex " + quoted_token(tok) + " has more than v/vt/vn");
      parts[n++] = tok.substr(start, slash == std::string_view::npos ? slash : slash - start);
      if (slash == std::string_view::npos) break;
      start = slash + 1;
    }
    const auto v = index(parts[0], tok, mesh_.vertex_count(), "vertex");
    if (n >= 2 && !(n == 3 && parts[1].empty())) index(parts[1], tok, SIZE_MAX, "texture");
    if (n == 3) index(parts[2], tok, SIZE_MAX, "normal");
    return static_cast<std::uint32_t>(v);
  }

  void face(std::string_view rest) {
    corners_.clear();
    for (std::string_view tok = next_token(rest); !tok.empty(); tok = next_token(rest))
      corners_.push_back(face_vertex(tok));
    if (corners_.size() < 3)
      fail("a face needs at least 3 vertices, got " + std::to_string(corners_.size()));
    // An object is numbered when its first face arrives: "o" lines without faces name
    // nothing.
    if (object_pending_) {
      mesh_.object(object_name_);
      object_pending_ = false;
    }
    mesh_.face(corners_);
  }

  void set_object(std::string_view name) {
    object_name_.assign(name);
    object_pending_ = true;
  }

  std::string_view text_;
  const std::string& name_;
  std::size_t line_ = 0;
  MeshBuilder mesh_;
  std::vector<std::uint32_t> corners_;
  std::string object_name_ = "default";
  bool object_pending_ = true;
};

}  // namespace

Mesh parse_obj(std::string_view text, const std::string& name) {
  return ObjParser(text, name).run();
}

Mesh load_obj(const std::string& path) {
  Mesh mesh = parse_obj(read_mesh_file(path), path);
  check_host_memory(path, mesh.vertices.size(), mesh.triangles.size());
  return mesh;
}

}  // namespace vkpick
