#include "load/mesh_readers.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#include "base/errors.h"
#include "base/names.h"
#include "load/mesh_io.h"

namespace vkpick {
namespace {

enum class Type { i8, u8, i16, u16, i32, u32, f32, f64 };
enum class Format { ascii, binary_le, binary_be };
constexpr std::pair<const char*, Format> kFormatNames[] = {
    {"ascii", Format::ascii},
    {"binary_little_endian", Format::binary_le},
    {"binary_big_endian", Format::binary_be}};

std::size_t type_size(Type t) {
  switch (t) {
    case Type::i8:
    case Type::u8: return 1;
    case Type::i16:
    case Type::u16: return 2;
    case Type::i32:
    case Type::u32:
    case Type::f32: return 4;
    case Type::f64: return 8;
  }
  return 0;
}

bool is_integer(Type t) {
  return t != Type::f32 && t != Type::f64;
}

std::optional<Type> parse_type(std::string_view s) {
  if (s == "char" || s == "int8") return Type::i8;
  if (s == "uchar" || s == "uint8") return Type::u8;
  if (s == "short" || s == "int16") return Type::i16;
  if (s == "ushort" || s == "uint16") return Type::u16;
  if (s == "int" || s == "int32") return Type::i32;
  if (s == "uint" || s == "uint32") return Type::u32;
  if (s == "float" || s == "float32") return Type::f32;
  if (s == "double" || s == "float64") return Type::f64;
  return std::nullopt;
}

struct Property {
  std::string name;
  Type type = Type::f32;  // the item type of a list
  bool is_list = false;
  Type count_type = Type::u8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
  std::size_t line = 0;
};

// A value as read: integers exactly, floating point as double (float widens exactly).
struct Value {
  bool integer = false;
  std::int64_t i = 0;
  double d = 0;
  double as_double() const { return integer ? static_cast<double>(i) : d; }
};

class PlyParser {
 public:
  PlyParser(std::string_view bytes, const std::string& name)
      : bytes_(bytes), name_(name), mesh_(name) {
    mesh_.object("default");  // PLY has no objects: every face is in one
  }

  Mesh run() {
    header();
    check_sizes();
    for (const Element& e : elements_) body_element(e);
    if (format_ == Format::ascii) {
      for (std::string_view line; next_line(line);)
        if (!next_token(line).empty())
          fail_line("data after the last element (the header declares fewer elements)");
    } else if (pos_ != bytes_.size()) {
      fail(std::to_string(bytes_.size() - pos_) + " bytes after the last element");
    }
    // Faces may come before the vertices they use: indices are range-checked here.
    return std::move(mesh_).finish();
  }

 private:
  [[noreturn]] void fail(const std::string& msg) const { throw InputError(name_ + ": " + msg); }
  [[noreturn]] void fail_header(const std::string& msg) const {
    fail("header line " + std::to_string(line_) + ": " + msg);
  }
  [[noreturn]] void fail_line(const std::string& msg) const {
    fail("line " + std::to_string(line_) + ": " + msg);
  }
  [[noreturn]] void fail_at(const std::string& msg) const {
    if (format_ == Format::ascii) fail_line(msg);
    fail("byte " + std::to_string(pos_) + ": " + msg);
  }

  // The next line (without its '\n'); false at the end of the bytes.
  bool next_line(std::string_view& line) {
    if (pos_ >= bytes_.size()) return false;
    std::size_t end = bytes_.find('\n', pos_);
    if (end == std::string_view::npos) end = bytes_.size();
    line = bytes_.substr(pos_, end - pos_);
    pos_ = end == bytes_.size() ? end : end + 1;
    ++line_;
    return true;
  }

  void header() {
    std::string_view line;
    if (!next_line(line) || next_token(line) != "ply" || !next_token(line).empty())
      fail("not a PLY file (the first line must be 'ply')");
    bool have_format = false;
    for (;;) {
      if (!next_line(line)) fail("the header has no end_header line");
      std::string_view rest = line;
      const std::string_view key = next_token(rest);
      if (key == "end_header") {
        if (!next_token(rest).empty()) fail_header("text after end_header");
        break;
      }
      if (key == "comment" || key == "obj_info" || key.empty()) continue;
      if (key == "format") {
        if (have_format) fail_header("a second format line");
        const std::string_view f = next_token(rest), version = next_token(rest);
        const std::optional<Format> format = value_in(kFormatNames, f);
        if (!format) fail_header("unknown format " + quoted_token(f));
        format_ = *format;
        if (version != "1.0" || !next_token(rest).empty())
          fail_header("expected 'format " + std::string(f) + " 1.0'");
        have_format = true;
      } else if (key == "element") {
        if (!have_format) fail_header("element before the format line");
        Element e;
        e.name = std::string(next_token(rest));
        const std::string_view count = next_token(rest);
        auto [p, ec] = std::from_chars(count.data(), count.data() + count.size(), e.count);
        if (e.name.empty() || count.empty() || ec != std::errc() ||
            p != count.data() + count.size() || !next_token(rest).empty())
          fail_header("expected 'element NAME COUNT' with a non-negative integer COUNT");
        for (const Element& o : elements_)
          if (o.name == e.name) fail_header("a second element " + quoted_token(e.name));
        e.line = line_;
        elements_.push_back(std::move(e));
      } else if (key == "property") {
        if (elements_.empty()) fail_header("property before any element");
        Property p;
        std::string_view t = next_token(rest);
        if (t == "list") {
          p.is_list = true;
          const auto ct = parse_type(next_token(rest));
          const auto it = parse_type(next_token(rest));
          if (!ct || !it) fail_header("expected 'property list COUNTTYPE ITEMTYPE NAME'");
          if (!is_integer(*ct)) fail_header("a list count must have an integer type");
          p.count_type = *ct;
          p.type = *it;
        } else {
          const auto ty = parse_type(t);
          if (!ty) fail_header("unknown property type " + quoted_token(t));
          p.type = *ty;
        }
        p.name = std::string(next_token(rest));
        if (p.name.empty() || !next_token(rest).empty()) fail_header("expected one property name");
        for (const Property& o : elements_.back().props)
          if (o.name == p.name) fail_header("a second property " + quoted_token(p.name));
        elements_.back().props.push_back(std::move(p));
      } else {
        fail_header("unknown header keyword " + quoted_token(key));
      }
    }
    if (!have_format) fail("the header has no format line");
    for (Element& e : elements_) {
      if (e.props.empty() && e.count > 0)
        fail("element " + quoted_token(e.name) + " (header line " + std::to_string(e.line) +
             ") has no properties");
      if (e.name == "vertex") vertex_ = &e;
      if (e.name == "face") face_ = &e;
    }
    if (!vertex_) fail("the header declares no 'vertex' element");
    if (!face_) fail("the header declares no 'face' element (a point cloud has no triangles)");
    const char* axes[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      bool found = false;
      for (std::size_t i = 0; i < vertex_->props.size(); ++i) {
        if (vertex_->props[i].name != axes[a]) continue;
        if (vertex_->props[i].is_list)
          fail(std::string("vertex property ") + axes[a] + " is a list");
        xyz_[a] = i;
        found = true;
      }
      if (!found) fail(std::string("the vertex element has no property ") + axes[a]);
    }
    bool found = false;
    for (std::size_t i = 0; i < face_->props.size(); ++i) {
      const Property& p = face_->props[i];
      if (p.name != "vertex_indices" && p.name != "vertex_index") continue;
      if (found) fail("the face element has both vertex_indices and vertex_index");
      if (!p.is_list || !is_integer(p.type))
        fail("face property " + quoted_token(p.name) + " must be a list of an integer type");
      indices_ = i;
      found = true;
    }
    if (!found) fail("the face element has no list property vertex_indices");
  }

  // Every element needs some bytes, so element counts the file cannot hold are refused
  // here, before any array is sized from them.
  void check_sizes() {
    const std::uint64_t body = bytes_.size() - pos_;
    std::uint64_t need = 0;
    for (const Element& e : elements_) {
      std::uint64_t per = 0;
      for (const Property& p : e.props)
        per += format_ == Format::ascii ? 2 : type_size(p.is_list ? p.count_type : p.type);
      const std::uint64_t min = sat_mul(e.count, per);
      // ASCII: one character and one separator per value; the very last may lack it.
      if (sat_add(need, min) > (format_ == Format::ascii ? body + 1 : body))
        fail("element " + quoted_token(e.name) + " declares " + std::to_string(e.count) +
             " entries, at least " + format_bytes(min) + ", but only " + format_bytes(body) +
             " follow the header");
      need = sat_add(need, min);
    }
    // Each face gives at least one triangle.
    check_host_memory(name_, vertex_->count, face_->count);
    mesh_.reserve(vertex_->count, face_->count);
  }

  // --- values -------------------------------------------------------------------------

  template <typename T>
  T load_binary() {
    if (bytes_.size() - pos_ < sizeof(T)) fail_at("the file ends inside an element");
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    const bool little = std::endian::native == std::endian::little;
    if ((format_ == Format::binary_le) != little)
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
    T v;
    std::memcpy(&v, raw, sizeof(T));
    return v;
  }

  Value read_binary(Type t) {
    Value v;
    v.integer = is_integer(t);
    switch (t) {
      case Type::i8: v.i = load_binary<std::int8_t>(); break;
      case Type::u8: v.i = load_binary<std::uint8_t>(); break;
      case Type::i16: v.i = load_binary<std::int16_t>(); break;
      case Type::u16: v.i = load_binary<std::uint16_t>(); break;
      case Type::i32: v.i = load_binary<std::int32_t>(); break;
      case Type::u32: v.i = load_binary<std::uint32_t>(); break;
      case Type::f32: v.d = load_binary<float>(); break;
      case Type::f64: v.d = load_binary<double>(); break;
    }
    return v;
  }

  Value read_ascii(Type t) {
    const std::string_view tok = next_token(line_rest_);
    if (tok.empty()) fail_at("the line ends before the element's last value");
    Value v;
    v.integer = is_integer(t);
    const char* b = tok.data();
    const char* e = b + tok.size();
    if (v.integer) {
      auto [p, ec] = std::from_chars(b, e, v.i);
      if (ec != std::errc() || p != e) fail_at("bad integer " + quoted_token(tok));
      static const std::int64_t lo[] = {INT8_MIN, 0, INT16_MIN, 0, INT32_MIN, 0};
      static const std::int64_t hi[] = {INT8_MAX,   UINT8_MAX, INT16_MAX,
                                        UINT16_MAX, INT32_MAX, UINT32_MAX};
      const auto k = static_cast<std::size_t>(t);
      if (v.i < lo[k] || v.i > hi[k])
        fail_at("integer " + quoted_token(tok) + " is out of its type's range");
    } else {
      if (b != e && *b == '+') ++b;  // from_chars takes no leading '+'
      auto [p, ec] = std::from_chars(b, e, v.d);
      if (ec == std::errc::result_out_of_range && p == e) {
        fail_at("number " + quoted_token(tok) + " is out of range");
      }
      if (ec != std::errc() || p != e) fail_at("bad number " + quoted_token(tok));
    }
    return v;
  }

  Value read(Type t) { return format_ == Format::ascii ? read_ascii(t) : read_binary(t); }

  std::uint64_t read_count(Type t, std::uint64_t item_size) {
    const Value v = read(t);
    if (v.i < 0) fail_at("negative list length " + std::to_string(v.i));
    const auto n = static_cast<std::uint64_t>(v.i);
    // A binary list cannot be longer than the bytes left (ASCII: than the line).
    const std::uint64_t left =
        format_ == Format::ascii ? line_rest_.size() / 2 + 1 : (bytes_.size() - pos_) / item_size;
    if (n > left)
      fail_at("a list of " + std::to_string(n) + " items does not fit in the data left");
    return n;
  }

  // A coordinate in double that is finite as a float.
  double coordinate(const Value& v, std::uint64_t index, char axis) const {
    const double d = v.as_double();
    if (!std::isfinite(d))
      fail("vertex " + std::to_string(index) + " has a non-finite " + axis + " coordinate");
    if (std::fabs(d) > static_cast<double>(std::numeric_limits<float>::max()))
      fail("vertex " + std::to_string(index) + " coordinate " + axis + " is out of float range");
    return d;
  }

  // --- body ---------------------------------------------------------------------------

  void begin_element() {
    if (format_ != Format::ascii) return;
    for (;;) {
      std::string_view line;
      if (!next_line(line)) fail_at("the file ends before the last element");
      line_rest_ = line;
      std::string_view probe = line;
      if (!next_token(probe).empty()) return;  // blank lines between elements are skipped
    }
  }

  void end_element() {
    if (format_ == Format::ascii && !next_token(line_rest_).empty())
      fail_line("more values than the element's properties");
  }

  void body_element(const Element& e) {
    const bool is_vertex = &e == vertex_, is_face = &e == face_;
    for (std::uint64_t n = 0; n < e.count; ++n) {
      begin_element();
      Value xyzv[3];
      for (std::size_t i = 0; i < e.props.size(); ++i) {
        const Property& p = e.props[i];
        if (!p.is_list) {
          const Value v = read(p.type);
          for (int a = 0; a < 3; ++a)
            if (is_vertex && xyz_[a] == i) xyzv[a] = v;
          continue;
        }
        const std::uint64_t k = read_count(p.count_type, type_size(p.type));
        if (is_face && i == indices_) {
          corners_.clear();
          for (std::uint64_t c = 0; c < k; ++c) {
            const Value v = read(p.type);
            if (v.i < 0)
              fail_at("face " + std::to_string(n) + " has negative vertex index " +
                      std::to_string(v.i));
            if (v.i > UINT32_MAX)
              fail_at("face " + std::to_string(n) + " vertex index is too large");
            corners_.push_back(static_cast<std::uint32_t>(v.i));
          }
          if (k < 3)
            fail_at("face " + std::to_string(n) + " has " + std::to_string(k) +
                    " vertices (a face needs at least 3)");
          mesh_.face(corners_);
        } else {
          for (std::uint64_t c = 0; c < k; ++c) read(p.type);
        }
      }
      if (is_vertex) {
        mesh_.vertex_exact(glm::dvec3(coordinate(xyzv[0], n, 'x'), coordinate(xyzv[1], n, 'y'),
                                      coordinate(xyzv[2], n, 'z')));
      }
      end_element();
    }
  }

  std::string_view bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
  std::string_view line_rest_;
  Format format_ = Format::ascii;
  std::vector<Element> elements_;
  const Element* vertex_ = nullptr;
  const Element* face_ = nullptr;
  std::size_t xyz_[3] = {0, 0, 0};
  std::size_t indices_ = 0;
  std::vector<std::uint32_t> corners_;
  MeshBuilder mesh_;
};

}  // namespace

Mesh parse_ply(std::string_view bytes, const std::string& name) {
  return PlyParser(bytes, name).run();
}

Mesh load_ply(const std::string& path) {
  return parse_ply(read_mesh_file(path), path);
}

}  // namespace vkpick
