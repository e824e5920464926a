// STL input: round trips through binary and ASCII STL files these tests write, the
// binary-vs-ASCII rule, and the refusals (a count the file cannot hold above all).
#include <gtest/gtest.h>

#include <sstream>

#include "base/errors.h"
#include "format_test_support.h"
#include "load/mesh_readers.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

std::string write_binary_stl(const std::vector<Tri>& tris, const std::string& header80) {
  std::string out = header80;
  out.resize(80, ' ');
  put<std::uint32_t>(out, static_cast<std::uint32_t>(tris.size()));
  for (const Tri& t : tris) {
    for (int c = 0; c < 3; ++c) put<float>(out, 0.0f);  // normal: ignored by the reader
    for (const glm::vec3& v : t)
      for (int c = 0; c < 3; ++c) put<float>(out, v[c]);
    put<std::uint16_t>(out, 0);
  }
  return out;
}

std::string write_ascii_stl(const std::vector<std::pair<std::string, std::vector<Tri>>>& solids) {
  std::ostringstream s;
  s.precision(9);  // enough digits for every float to read back exactly
  for (const auto& [name, tris] : solids) {
    s << "solid " << name << "\n";
    for (const Tri& t : tris) {
      s << "  facet normal 0 0 1\n    outer loop\n";
      for (const glm::vec3& v : t) s << "      vertex " << v.x << " " << v.y << " " << v.z << "\n";
      s << "    endloop\n  endfacet\n";
    }
    s << "endsolid " << name << "\r\n";
  }
  return s.str();
}

TEST(StlFormat, RoundTripBinary) {
  const std::vector<Tri> tris = fan_triangles(reference_polygons());
  for (const char* header :
       {"binary STL from the vkpick tests", "solid looks like ASCII but is not"}) {
    const Mesh m = parse_stl(write_binary_stl(tris, header), "t.stl");
    expect_same_triangles(m, tris);
    EXPECT_EQ(m.vertices.size(), 3 * tris.size());  // STL shares no vertices
    EXPECT_EQ(m.object_names, std::vector<std::string>{"default"});
  }
}

TEST(StlFormat, RoundTripAsciiWithSolidsAsObjects) {
  const std::vector<Tri> tris = fan_triangles(reference_polygons());
  const std::vector<Tri> a(tris.begin(), tris.begin() + 4), b(tris.begin() + 4, tris.end());
  TempFile f("two.stl", write_ascii_stl({{"first part", a}, {"", b}, {"first part", a}}));
  const Mesh m = load_stl(f.path());
  std::vector<Tri> want = tris;
  want.insert(want.end(), a.begin(), a.end());
  expect_same_triangles(m, want);
  ASSERT_EQ(m.object_names, (std::vector<std::string>{"first part", "default"}));
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    EXPECT_EQ(m.triangle_object[i], (i >= 4 && i < tris.size()) ? 1u : 0u) << i;
}

void expect_refused(const std::string& bytes, const std::string& words) {
  expect_input_error([&] { parse_stl(bytes, "bad.stl"); }, "bad.stl", words, bytes.substr(0, 200));
}

TEST(StlFormat, RefusesACountTheFileCannotHold) {
  const std::vector<Tri> tris = fan_triangles(reference_polygons());
  std::string bytes = write_binary_stl(tris, "hostile");
  bytes.replace(80, 4, std::string("\xff\xff\xff\xff", 4));
  expect_refused(bytes,
                 "binary STL header claims 4294967295 triangles (200.0 GiB), but the file has 584 "
                 "bytes, room for 10 triangles");
  expect_refused(std::string(40, 'x'), "not an STL file");
  std::string zero = write_binary_stl({}, "empty");
  expect_refused(zero, "no triangles");
}

TEST(StlFormat, RefusesMalformedAscii) {
  const std::string facet =
      "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 "
      "0\nendloop\nendfacet\n";
  expect_refused("solid x\n" + facet, "expected 'facet' or 'endsolid', got the end of the file");
  expect_refused("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\nendloop\n",
                 "bad.stl:5: bad number 'endloop'");
  expect_refused("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nan\n",
                 "bad.stl:4: coordinate 'nan'");
  expect_refused("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 1e39\n",
                 "not a finite float");
  expect_refused("solid x\n" + facet + "endsolid x\ngarbage\n", "bad.stl:10: expected 'solid'");
  expect_refused("solid x\nendsolid x\n", "no triangles");
}

}  // namespace
}  // namespace vkpick::test
