// PLY input: round trips through PLY files these tests write (ASCII, binary little and
// big endian; float and double coordinates; every integer list type), and the refusals.
#include <gtest/gtest.h>

#include <sstream>

#include "base/errors.h"
#include "format_test_support.h"
#include "load/mesh_io.h"
#include "load/mesh_readers.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

struct PlyStyle {
  std::string format = "ascii";  // ascii | binary_little_endian | binary_big_endian
  bool double_coords = false;
  std::string count_type = "uchar";
  std::string index_type = "int";
  bool extras = false;  // extra vertex properties, an extra element, a face property
};

template <typename T>
void put_as(std::string& out, double v, bool be) {
  put<T>(out, static_cast<T>(v), be);
}

// The PLY types but double (which any other name writes), by their two names.
struct PlyType {
  const char* name;
  const char* alias;
  void (*put)(std::string& out, double v, bool be);
};
constexpr PlyType kPlyTypes[] = {
    {"char", "int8", put_as<std::int8_t>},    {"uchar", "uint8", put_as<std::uint8_t>},
    {"short", "int16", put_as<std::int16_t>}, {"ushort", "uint16", put_as<std::uint16_t>},
    {"int", "int32", put_as<std::int32_t>},   {"uint", "uint32", put_as<std::uint32_t>},
    {"float", "float32", put_as<float>}};

void put_typed(std::string& out, const std::string& type, double v, bool be) {
  for (const PlyType& t : kPlyTypes)
    if (type == t.name || type == t.alias) return t.put(out, v, be);
  put_as<double>(out, v, be);
}

std::string write_ply(const PolygonMesh& p, const PlyStyle& s) {
  const bool ascii = s.format == "ascii", be = s.format == "binary_big_endian";
  const std::string ct = s.double_coords ? "double" : "float";
  std::ostringstream h;
  h << "ply\nformat " << s.format << " 1.0\ncomment written by the vkpick tests\n";
  h << "element vertex " << p.vertices.size() << "\n";
  if (s.extras) h << "property uchar red\n";
  h << "property " << ct << " x\nproperty " << ct << " y\nproperty " << ct << " z\n";
  if (s.extras) h << "property float nx\nproperty list uchar int tags\n";
  if (s.extras) h << "element edge 1\nproperty int vertex1\nproperty int vertex2\n";
  h << "element face " << p.faces.size() << "\n";
  if (s.extras) h << "property ushort flags\n";
  h << "property list " << s.count_type << " " << s.index_type << " vertex_indices\n";
  h << "end_header\n";
  std::string out = h.str();
  std::ostringstream a;
  a.precision(17);
  for (const glm::vec3& v : p.vertices) {
    if (ascii) {
      if (s.extras) a << "255 ";
      // Floats as their exact double values: the reader must round them to the same float.
      a << double(v.x) << " " << double(v.y) << " " << double(v.z);
      if (s.extras) a << " 0.5 2 7 8";
      a << "\n";
    } else {
      if (s.extras) put_typed(out, "uchar", 255, be);
      for (int c = 0; c < 3; ++c) put_typed(out, ct, double(v[c]), be);
      if (s.extras) {
        put_typed(out, "float", 0.5, be);
        put_typed(out, "uchar", 2, be);
        put_typed(out, "int", 7, be);
        put_typed(out, "int", 8, be);
      }
    }
  }
  if (s.extras) {
    if (ascii)
      a << "0 1\n";
    else {
      put_typed(out, "int", 0, be);
      put_typed(out, "int", 1, be);
    }
  }
  for (const auto& f : p.faces) {
    if (ascii) {
      if (s.extras) a << "3 ";
      a << f.size();
      for (auto i : f) a << " " << i;
      a << "\n";
    } else {
      if (s.extras) put_typed(out, "ushort", 3, be);
      put_typed(out, s.count_type, double(f.size()), be);
      for (auto i : f) put_typed(out, s.index_type, i, be);
    }
  }
  return out + a.str();
}

void round_trip(const PlyStyle& s) {
  const PolygonMesh p = reference_polygons();
  const std::string bytes = write_ply(p, s);
  const Mesh m = parse_ply(bytes, "t.ply");
  SCOPED_TRACE(s.format + " " + (s.double_coords ? "double" : "float") + " list " + s.count_type +
               " " + s.index_type);
  expect_same_triangles(m, fan_triangles(p));
  EXPECT_EQ(m.vertices.size(), p.vertices.size());
  ASSERT_EQ(m.object_names, std::vector<std::string>{"default"});
}

TEST(PlyFormat, RoundTripAscii) {
  round_trip({});
  round_trip({.format = "ascii", .double_coords = true, .extras = true});
}

TEST(PlyFormat, RoundTripBinaryEveryListType) {
  for (const char* fmt : {"binary_little_endian", "binary_big_endian"})
    for (bool dbl : {false, true})
      for (const char* count :
           {"uchar", "char", "ushort", "short", "int", "uint", "uint8", "int32"})
        for (const char* index : {"uchar", "ushort", "short", "int", "uint", "int32", "uint32"})
          round_trip(
              {.format = fmt, .double_coords = dbl, .count_type = count, .index_type = index});
  round_trip({.format = "binary_big_endian", .extras = true});
  round_trip({.format = "binary_little_endian", .double_coords = true, .extras = true});
}

TEST(PlyFormat, ReadsAFileThroughLoadPly) {
  const PolygonMesh p = reference_polygons();
  TempFile f("shape.ply", write_ply(p, {.format = "binary_little_endian"}));
  const Mesh m = load_ply(f.path());
  expect_same_triangles(m, fan_triangles(p));
  EXPECT_EQ(m.source, f.path());
}

void expect_refused(const std::string& bytes, const std::string& words) {
  expect_input_error([&] { parse_ply(bytes, "bad.ply"); }, "bad.ply", words, bytes.substr(0, 200));
}

const char* kHead =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
    "end_header\n";

TEST(PlyFormat, RefusesMalformedInput) {
  expect_refused("", "not a PLY file");
  expect_refused("plx\n", "not a PLY file");
  expect_refused("ply\nformat ascii 1.0\nelement vertex 0\n", "no end_header");
  expect_refused("ply\nformat cbor 1.0\nend_header\n", "header line 2: unknown format");
  expect_refused("ply\nformat ascii 2.0\nend_header\n", "header line 2");
  expect_refused("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n",
                 "header line 4: unknown property type 'quad'");
  expect_refused("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", "header line 3");
  expect_refused(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0\n",
      "no property z");
  expect_refused(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n",
      "no 'face' element");
  expect_refused(
      "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
      "property float z\nelement face 0\nproperty list float int vertex_indices\n"
      "end_header\n",
      "integer type");
  expect_refused(std::string(kHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "vertex index 3 of 3");
  expect_refused(std::string(kHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", "negative vertex index");
  expect_refused(std::string(kHead) + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "face 0 has 2 vertices");
  expect_refused(std::string(kHead) + "0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n", "non-finite");
  expect_refused(std::string(kHead) + "0 0 1e39\n1 0 0\n0 1 0\n3 0 1 2\n", "out of float range");
  expect_refused(std::string(kHead) + "0 0 x\n1 0 0\n0 1 0\n3 0 1 2\n", "line 10: bad number 'x'");
  expect_refused(std::string(kHead) + "0 0 0 7\n1 0 0\n0 1 0\n3 0 1 2\n", "line 10: more values");
  expect_refused(std::string(kHead) + "0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "line 10: the line ends");
  expect_refused(std::string(kHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n0 0 0\n",
                 "after the last element");
  expect_refused(std::string(kHead) + "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n",
                 "out of its type's range");
}

TEST(PlyFormat, RefusesBinaryTruncationAndTrailingBytes) {
  const PolygonMesh p = reference_polygons();
  const std::string good = write_ply(p, {.format = "binary_little_endian"});
  expect_refused(good.substr(0, good.size() - 1), "does not fit in the data left");
  expect_refused(good.substr(0, good.size() - 13), "ends inside an element");
  expect_refused(good + "x", "1 bytes after the last element");
  std::string nan = write_ply(p, {.format = "binary_big_endian"});
  // The first vertex's x in big-endian float: 7f c0 00 00 is a quiet NaN.
  const std::size_t body = nan.find("end_header\n") + 11;
  nan.replace(body, 4, std::string("\x7f\xc0\x00\x00", 4));
  expect_refused(nan, "non-finite");
}

// A header claiming billions of faces (or vertices, or list items) is refused from the file
// size alone: nothing is sized from the count.
TEST(PlyFormat, RefusesCountsTheFileCannotHold) {
  const std::string head =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 4000000000\n"
      "property list uchar uint vertex_indices\nend_header\n";
  std::string body;
  for (int i = 0; i < 9; ++i) put<float>(body, float(i));
  put<std::uint8_t>(body, 3);
  for (std::uint32_t i = 0; i < 3; ++i) put<std::uint32_t>(body, i);
  expect_refused(head + body,
                 "element 'face' declares 4000000000 entries, at least 3.7 GiB, but only 49 bytes "
                 "follow the header");

  expect_refused(
      "ply\nformat ascii 1.0\nelement vertex 18446744073709551615\nproperty double x\n"
      "property double y\nproperty double z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n0 0 0\n",
      "declares 18446744073709551615 entries");

  // One face whose list length (uint32) claims more items than there are bytes.
  std::string list_head =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uint int vertex_indices\nend_header\n";
  std::string list_body;
  for (int i = 0; i < 9; ++i) put<float>(list_body, float(i), true);
  put<std::uint32_t>(list_body, 0xffffffffu, true);
  put<std::int32_t>(list_body, 0, true);
  expect_refused(list_head + list_body, "a list of 4294967295 items does not fit");
}

TEST(PlyFormat, RefusesMeshesOverTheHostMemoryBudget) {
  // The budget check itself, with a small budget: how large the mesh is and what fits.
  try {
    check_host_memory("big.ply", 1000000, 3000000000ull, 1ull << 30);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("3000000000 triangles"), std::string::npos) << msg;
    EXPECT_NE(msg.find("178.8 GiB"), std::string::npos) << msg;
    EXPECT_NE(msg.find("1.0 GiB is available, room for 16214716 triangles"), std::string::npos)
        << msg;
  }
  EXPECT_NO_THROW(check_host_memory("small.ply", 3, 1, 1ull << 30));
  EXPECT_THROW(check_host_memory("x", UINT64_MAX, UINT64_MAX, UINT64_MAX - 1), InputError);
}

}  // namespace
}  // namespace vkpick::test
