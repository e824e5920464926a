// Determinism on the host (docs/conventions.md, "Determinism"): the CPU reference gives
// byte-identical hits whatever the thread count, and the mesh readers give the same
// triangles (the same content hash) on every read and across formats.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "cast/reference.h"
#include "format_test_support.h"
#include "load/builtin_scenes.h"
#include "load/mesh_readers.h"
#include "scene/camera.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

TEST(Determinism, ReferenceFrameIsByteIdenticalForEveryThreadCount) {
  for (const char* name : {"room", "spheres?n=6"}) {
    const BuiltinScene scene = builtin_at(name, 64, 48);
    const gpu::View view = view_at_start(scene.camera);
    const std::vector<gpu::Triangle> tris = to_gpu_triangles(scene.mesh);
    std::vector<gpu::Hit> first(64 * 48);
    reference_cast_frame(tris, view, first, 1);
    std::size_t hits = 0;
    for (const gpu::Hit& h : first) hits += h.prim >= 0;
    EXPECT_GT(hits, first.size() / 20) << name << ": the camera sees the scene";
    for (unsigned threads : {1u, 2u, 3u, 7u, 0u}) {
      std::vector<gpu::Hit> again(first.size());
      reference_cast_frame(tris, view, again, threads);
      EXPECT_TRUE(same_bytes(first, again)) << name << " with " << threads << " threads";
    }
  }
}

TEST(Determinism, SameTrianglesFromEveryFormat) {
  // One triangle soup written as OBJ (no o/g: object "default"), ASCII PLY and binary STL:
  // the same triangles in the same order and the same single object, so the same hash.
  const PolygonMesh p = reference_polygons();
  std::ostringstream obj, ply;
  obj.precision(9);
  ply.precision(9);
  ply << "ply\nformat ascii 1.0\nelement vertex " << p.vertices.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << p.faces.size()
      << "\nproperty list uchar uint vertex_indices\nend_header\n";
  for (const glm::vec3& v : p.vertices) {
    obj << "v " << v.x << " " << v.y << " " << v.z << "\n";
    ply << v.x << " " << v.y << " " << v.z << "\n";
  }
  for (const auto& f : p.faces) {
    obj << "f";
    ply << f.size();
    for (auto i : f) {
      obj << " " << i + 1;
      ply << " " << i;
    }
    obj << "\n";
    ply << "\n";
  }
  std::string stl(80, ' ');
  const std::vector<Tri> tris = fan_triangles(p);
  put<std::uint32_t>(stl, static_cast<std::uint32_t>(tris.size()));
  for (const Tri& t : tris) {
    for (int c = 0; c < 3; ++c) put<float>(stl, 0.0f);
    for (const glm::vec3& v : t)
      for (int c = 0; c < 3; ++c) put<float>(stl, v[c]);
    put<std::uint16_t>(stl, 0);
  }
  const std::string h_obj = mesh_hash(parse_obj(obj.str(), "a.obj"));
  EXPECT_EQ(h_obj, mesh_hash(parse_obj(obj.str(), "again.obj")));
  EXPECT_EQ(h_obj, mesh_hash(parse_ply(ply.str(), "a.ply")));
  EXPECT_EQ(h_obj, mesh_hash(parse_stl(stl, "a.stl")));
}

}  // namespace
}  // namespace vkpick::test
