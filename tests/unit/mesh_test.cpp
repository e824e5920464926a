#include "scene/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "base/errors.h"
#include "load/load_mesh.h"
#include "test_support.h"

namespace vkpick {
namespace {

using test::error_of;

// Two triangles over four vertices, one of them unused, and two objects.
Mesh small_mesh() {
  Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  m.triangles = {{0, 1, 2}, {2, 1, 0}};
  m.triangle_object = {0, 1};
  m.object_names = {"a", "bc"};
  m.source = "small";
  return m;
}

TEST(MeshHash, MatchesTheDocumentedFnv1aLayout) {
  // Worked out independently of this code from the layout in mesh.h (u32 count, 9 f32 and
  // a u32 object per triangle, u32 count and length-prefixed names; FNV-1a 64).
  EXPECT_EQ(mesh_hash(small_mesh()), "d4bc11f978074295");
  EXPECT_EQ(mesh_hash(small_mesh()), mesh_hash(small_mesh()));
}

TEST(MeshHash, IgnoresUnusedVerticesAndNumbering) {
  const std::string h = mesh_hash(small_mesh());
  Mesh m = small_mesh();
  m.vertices[3] = {9, 9, 9};  // unused
  m.vertices.push_back({1, 2, 3});
  m.source = "elsewhere";
  EXPECT_EQ(mesh_hash(m), h);
  // The same triangles over renumbered vertices.
  Mesh r = small_mesh();
  r.vertices = {{0, 1, 0}, {0, 0, 0}, {1, 0, 0}};
  r.triangles = {{1, 2, 0}, {0, 2, 1}};
  EXPECT_EQ(mesh_hash(r), h);
}

TEST(MeshHash, SensitiveToEveryPart) {
  const std::string h = mesh_hash(small_mesh());
  Mesh m = small_mesh();
  m.vertices[1].x = std::nextafter(1.0f, 2.0f);  // one ulp
  EXPECT_NE(mesh_hash(m), h);
  m = small_mesh();
  std::swap(m.triangles[0], m.triangles[1]);  // order
  EXPECT_NE(mesh_hash(m), h);
  m = small_mesh();
  m.triangles[0] = {1, 2, 0};  // same triangle, other first vertex
  EXPECT_NE(mesh_hash(m), h);
  m = small_mesh();
  m.triangle_object = {1, 0};
  EXPECT_NE(mesh_hash(m), h);
  m = small_mesh();
  m.object_names[1] = "bd";
  EXPECT_NE(mesh_hash(m), h);
  m = small_mesh();
  m.object_names = {"ab", "c"};  // same bytes, other split
  EXPECT_NE(mesh_hash(m), h);
  m = small_mesh();
  m.triangles.pop_back();
  m.triangle_object.pop_back();
  EXPECT_NE(mesh_hash(m), h);
  EXPECT_EQ(mesh_hash(m).size(), 16u);
}

TEST(MeshNormal, HandComputed) {
  Mesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 3, 0}, {0, 0, 1}, {1, 1, 1}, {2, 2, 2}};
  m.triangles = {{0, 1, 2}, {0, 2, 1}, {0, 3, 2}, {1, 2, 3}, {0, 4, 5}};
  EXPECT_EQ(geometric_normal(m, 0), glm::vec3(0, 0, 1));
  EXPECT_EQ(geometric_normal(m, 1), glm::vec3(0, 0, -1));
  EXPECT_EQ(geometric_normal(m, 2), glm::vec3(-1, 0, 0));
  // (-2,3,0) x (-2,0,1) = (3, 2, 6), length 7.
  EXPECT_VEC3_NEAR(geometric_normal(m, 3), glm::vec3(3, 2, 6) / 7.0f, 1e-6f);
  EXPECT_EQ(geometric_normal(m, 4), glm::vec3(0));  // zero area
  EXPECT_THROW(geometric_normal(m, 5), std::out_of_range);
}

TEST(MeshGpu, TrianglesKeepOrderAndFlagZeroArea) {
  Mesh m = small_mesh();
  m.triangles.push_back({3, 3, 3});
  m.triangle_object.push_back(0);
  const auto tris = to_gpu_triangles(m);
  ASSERT_EQ(tris.size(), 3u);
  EXPECT_EQ(tris[0].v0, glm::vec4(0, 0, 0, 1));
  EXPECT_EQ(tris[0].v1, glm::vec4(1, 0, 0, 0));
  EXPECT_EQ(tris[0].v2, glm::vec4(0, 1, 0, 0));
  EXPECT_EQ(tris[1].v0, glm::vec4(0, 1, 0, 1));
  EXPECT_EQ(tris[2].v0, glm::vec4(5, 5, 5, 0));
}

TEST(MeshValidate, Errors) {
  EXPECT_NO_THROW(validate_mesh(small_mesh()));
  Mesh m = small_mesh();
  m.vertices[3].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(error_of<InputError>([&] { validate_mesh(m); }).find("non-finite"), std::string::npos);
  m = small_mesh();
  m.vertices[0].z = std::numeric_limits<float>::infinity();
  EXPECT_NE(error_of<InputError>([&] { validate_mesh(m); }).find("small"), std::string::npos);
  m = small_mesh();
  m.triangles[1].z = 4;
  EXPECT_NE(error_of<InputError>([&] { validate_mesh(m); }).find("index 4"), std::string::npos);
  m = small_mesh();
  m.triangle_object[1] = 2;
  EXPECT_NE(error_of<InputError>([&] { validate_mesh(m); }).find("object"), std::string::npos);
  m = small_mesh();
  m.triangle_object.pop_back();
  error_of<InputError>([&] { validate_mesh(m); });
  m = small_mesh();
  m.triangles.clear();
  m.triangle_object.clear();
  EXPECT_NE(error_of<InputError>([&] { validate_mesh(m); }).find("no triangles"),
            std::string::npos);
}

TEST(MeshBuilder, NumbersObjectsByFirstUseAndTriangulatesFans) {
  MeshBuilder b("built");
  for (int i = 0; i < 5; ++i) b.vertex({float(i), float(i * i), 0});
  b.object("first");
  const std::uint32_t pentagon[5] = {0, 1, 2, 3, 4};
  b.face(pentagon);  // three triangles, fanned from corner 0
  b.object("second");
  b.triangle(4, 3, 2);
  b.object("first");  // already used: its id comes back
  b.triangle(1, 2, 3);
  const std::uint32_t two[2] = {0, 1};
  b.face(two);  // too few corners: nothing
  const Mesh m = std::move(b).finish();
  EXPECT_EQ(m.source, "built");
  EXPECT_EQ(m.object_names, (std::vector<std::string>{"first", "second"}));
  EXPECT_EQ(m.triangles,
            (std::vector<glm::uvec3>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {4, 3, 2}, {1, 2, 3}}));
  EXPECT_EQ(m.triangle_object, (std::vector<std::uint32_t>{0, 0, 0, 1, 0}));
}

TEST(MeshBuilder, FinishValidates) {
  MeshBuilder empty("nothing");
  empty.object("o");
  empty.vertex({0, 0, 0});
  EXPECT_EQ(error_of<InputError>([&] { (void)std::move(empty).finish(); }),
            "nothing: no triangles (empty mesh)");
  MeshBuilder far("far");
  far.object("o");
  far.vertex({0, 0, 0});
  far.triangle(0, 0, 7);
  EXPECT_EQ(error_of<InputError>([&] { (void)std::move(far).finish(); }),
            "far: triangle 0 uses vertex index 7 of 1 vertices");
  MeshBuilder nameless("nameless");
  nameless.vertex({0, 0, 0});
  EXPECT_THROW(nameless.triangle(0, 0, 0), std::logic_error);
}

TEST(MeshLoad, DispatchesByNameAndExtension) {
  test::TempFile obj("upper.OBJ", "o q\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  Mesh m = load_mesh(obj.path());
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.object_names, std::vector<std::string>{"q"});
  EXPECT_EQ(load_mesh("builtin:tri").triangles.size(), 1u);
  std::string msg = error_of<InputError>([] { load_mesh("scene.xyz"); });
  EXPECT_NE(msg.find("scene.xyz"), std::string::npos) << msg;
  for (const char* ext : {".obj", ".ply", ".stl", ".gltf", ".glb", "builtin:"})
    EXPECT_NE(msg.find(ext), std::string::npos) << msg;
  msg = error_of<InputError>([] { load_mesh("no_extension"); });
  EXPECT_NE(msg.find(".obj"), std::string::npos) << msg;
  msg = error_of<InputError>([] { load_mesh("builtin:nosuch"); });
  EXPECT_NE(msg.find("nosuch"), std::string::npos) << msg;
  msg = error_of<InputError>([] { load_mesh("/nonexistent/m.obj"); });
  EXPECT_NE(msg.find("/nonexistent/m.obj"), std::string::npos) << msg;
}

TEST(MeshLoad, OtherFormatsByExtension) {
  // One triangle each; the readers' own tests cover the formats, this only the dispatch.
  test::TempFile ply("t.Ply",
                     "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                     "property float y\nproperty float z\nelement face 1\n"
                     "property list uchar int vertex_indices\nend_header\n"
                     "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  test::TempFile stl("t.stl",
                     "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                     "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n");
  for (const std::string& path : {ply.path(), stl.path()}) {
    const Mesh m = load_mesh(path);
    ASSERT_EQ(m.triangles.size(), 1u) << path;
    EXPECT_EQ(m.vertices[m.triangles[0].y], glm::vec3(1, 0, 0)) << path;
  }
  // A .gltf that is not JSON reaches the glTF reader, which names the file.
  test::TempFile gltf("t.gltf", "not json");
  EXPECT_NE(error_of<InputError>([&] { load_mesh(gltf.path()); }).find(gltf.path()),
            std::string::npos);
}

}  // namespace
}  // namespace vkpick
