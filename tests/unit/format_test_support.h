// What the mesh-format tests share: one reference polygon mesh, its triangles in the
// documented order (fan triangulation, file order), byte writers for the formats the
// tests write themselves, and the triangle-by-triangle comparison.
#ifndef VKPICK_TESTS_UNIT_FORMAT_TEST_SUPPORT_H
#define VKPICK_TESTS_UNIT_FORMAT_TEST_SUPPORT_H

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "base/errors.h"
#include "scene/mesh.h"

namespace vkpick::test {

struct PolygonMesh {
  std::vector<glm::vec3> vertices;
  std::vector<std::vector<std::uint32_t>> faces;  // k >= 3 corners each
};

// A small closed-ish shape with a quad, a triangle, a pentagon and coordinates that are
// not exact decimals, so float rounding in a reader shows.
inline PolygonMesh reference_polygons() {
  PolygonMesh p;
  p.vertices = {{0, 0, 0},
                {1, 0, 0},
                {1, 1, 0},
                {0, 1, 0},
                {0, 0, 1},
                {1, 0, 1},
                {1, 1, 1},
                {0, 1, 1},
                {0.5f, 1.5f, 0.5f},
                {0.1f, -3.3f, 1e5f},
                {-2.75e-7f, 123456.79f, -0.3f}};
  p.faces = {{0, 1, 2, 3}, {4, 5, 6, 7}, {2, 3, 8}, {0, 1, 5, 9, 4}, {6, 7, 8}, {10, 8, 9}};
  return p;
}

using Tri = std::array<glm::vec3, 3>;

// Fan triangulation (v0, vi, vi+1), faces in order: the documented numbering.
inline std::vector<Tri> fan_triangles(const PolygonMesh& p) {
  std::vector<Tri> out;
  for (const auto& f : p.faces)
    for (std::size_t i = 1; i + 1 < f.size(); ++i)
      out.push_back({p.vertices[f[0]], p.vertices[f[i]], p.vertices[f[i + 1]]});
  return out;
}

inline std::vector<Tri> mesh_triangles(const Mesh& m) {
  std::vector<Tri> out;
  for (const auto& t : m.triangles)
    out.push_back({m.vertices[t.x], m.vertices[t.y], m.vertices[t.z]});
  return out;
}

// Same triangles in the same order, every coordinate bit for bit.
inline void expect_same_triangles(const Mesh& m, const std::vector<Tri>& want) {
  const std::vector<Tri> got = mesh_triangles(m);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c)
        EXPECT_EQ(std::bit_cast<std::uint32_t>(got[i][k][c]),
                  std::bit_cast<std::uint32_t>(want[i][k][c]))
            << "triangle " << i << " corner " << k << " axis " << c << ": " << got[i][k][c]
            << " vs " << want[i][k][c];
  EXPECT_EQ(m.triangle_object.size(), m.triangles.size());
}

// Little- or big-endian bytes of a trivially copyable value.
template <typename T>
void put(std::string& out, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big))
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(b, sizeof(T));
}

inline std::string base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t n = (std::uint8_t(bytes[i]) << 16) | (std::uint8_t(bytes[i + 1]) << 8) |
                            std::uint8_t(bytes[i + 2]);
    out += {k[n >> 18], k[(n >> 12) & 63], k[(n >> 6) & 63], k[n & 63]};
  }
  if (i + 1 == bytes.size()) {
    const std::uint32_t n = std::uint8_t(bytes[i]) << 16;
    out += {k[n >> 18], k[(n >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const std::uint32_t n = (std::uint8_t(bytes[i]) << 16) | (std::uint8_t(bytes[i + 1]) << 8);
    out += {k[n >> 18], k[(n >> 12) & 63], k[(n >> 6) & 63], '='};
  }
  return out;
}

// Expects parse() to refuse its input with an InputError of one line that names the file
// `name` and contains `words`; `shown` says what was accepted when it does not throw.
template <typename F>
void expect_input_error(F&& parse, const std::string& name, const std::string& words,
                        const std::string& shown = {}) {
  try {
    parse();
    ADD_FAILURE() << "accepted: " << shown;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(name), std::string::npos) << msg;
    EXPECT_NE(msg.find(words), std::string::npos) << "expected '" << words << "' in: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

}  // namespace vkpick::test

#endif  // VKPICK_TESTS_UNIT_FORMAT_TEST_SUPPORT_H
