#include "load/builtin_scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "base/errors.h"
#include "cast/reference.h"
#include "load/load_mesh.h"
#include "test_support.h"

namespace vkpick {
namespace {

using test::error_of;

std::size_t zero_area(const Mesh& m) {
  std::size_t n = 0;
  for (const auto& t : to_gpu_triangles(m)) n += t.v0.w == 0.0f;
  return n;
}

TEST(BuiltinScenes, NamesListed) {
  EXPECT_EQ(builtin_names(), (std::vector<std::string>{"orbit", "room", "spheres", "tri"}));
  for (const std::string& name : builtin_names()) {
    const BuiltinScene s = make_builtin(name == "spheres" ? "spheres?n=3" : name);
    EXPECT_NO_THROW(validate_mesh(s.mesh)) << name;
    EXPECT_EQ(zero_area(s.mesh), 0u) << name;
    EXPECT_NO_THROW(view_frame_at(s.camera, 0.0)) << name;
    EXPECT_EQ(s.mesh.source.rfind("builtin:" + name, 0), 0u) << s.mesh.source;
  }
}

TEST(BuiltinScenes, Tri) {
  const BuiltinScene s = make_builtin("tri");
  ASSERT_EQ(s.mesh.triangles.size(), 1u);
  const auto& t = s.mesh.triangles[0];
  EXPECT_EQ(s.mesh.vertices[t.x], glm::vec3(-1, -1, 0));
  EXPECT_EQ(s.mesh.vertices[t.y], glm::vec3(1, -1, 0));
  EXPECT_EQ(s.mesh.vertices[t.z], glm::vec3(0, 1, 0));
  EXPECT_EQ(s.mesh.object_names, std::vector<std::string>{"triangle"});
  EXPECT_TRUE(s.camera.is_static);
  // The centre pixel sees the triangle, a corner does not.
  const gpu::View v = make_gpu_view(view_frame_at(s.camera, 0.0), s.camera);
  const auto tris = to_gpu_triangles(s.mesh);
  const glm::uvec2 px[] = {{s.camera.width / 2, s.camera.height / 2}, {0, 0}};
  gpu::Hit hits[2];
  reference_cast_pixels(tris, v, px, hits);
  EXPECT_EQ(hits[0].prim, 0);
  EXPECT_NEAR(hits[0].t, 3.0f, 0.01f);  // eye (0, 0, 3), plane z = 0
  EXPECT_EQ(hits[1].prim, -1);
  // the builtin: prefix is accepted too
  EXPECT_EQ(make_builtin("builtin:tri").mesh.triangles.size(), 1u);
}

TEST(BuiltinScenes, SpecsNameBuiltinsOnlyByTheirPrefix) {
  EXPECT_TRUE(is_builtin_spec("builtin:tri"));
  EXPECT_TRUE(is_builtin_spec("builtin:spheres?n=2"));
  EXPECT_TRUE(
      is_builtin_spec("builtin:"));  // a builtin spec naming no scene: make_builtin refuses it
  EXPECT_FALSE(is_builtin_spec("tri"));
  EXPECT_FALSE(is_builtin_spec("builtin"));
  EXPECT_FALSE(is_builtin_spec("meshes/builtin:tri.obj"));
  EXPECT_FALSE(is_builtin_spec("Builtin:tri"));
  // Through load_mesh, the spec is the scene; a file of that name is never looked for.
  EXPECT_EQ(load_mesh("builtin:spheres?n=2").source, "builtin:spheres?n=2");
  EXPECT_NE(
      error_of<InputError>([] { (void)load_mesh("builtin:"); }).find("unknown builtin scene ''"),
      std::string::npos);
}

TEST(BuiltinScenes, RoomHasNamedObjects) {
  const BuiltinScene s = make_builtin("room");
  const Mesh& m = s.mesh;
  // floor and ceiling 8 x 10 quads, back and front walls 8 x 3, side walls 10 x 3, a
  // table of 5 boxes, a box, and a UV sphere of 24 segments and 16 rings.
  EXPECT_EQ(m.triangles.size(), 160u + 160 + 48 + 48 + 60 + 60 + 60 + 12 + (2 * 24 * 15));
  for (const char* name : {"floor", "ceiling", "wall_back", "wall_front", "wall_left", "wall_right",
                           "table", "box", "sphere"})
    EXPECT_NE(std::find(m.object_names.begin(), m.object_names.end(), name), m.object_names.end())
        << name;
  // Every object owns triangles.
  std::set<std::uint32_t> used(m.triangle_object.begin(), m.triangle_object.end());
  EXPECT_EQ(used.size(), m.object_names.size());
  EXPECT_EQ(s.camera.width, 640u);
  EXPECT_EQ(s.camera.height, 480u);
  EXPECT_FALSE(s.camera.is_static);
  EXPECT_NO_THROW(view_frame_at(s.camera, s.camera.duration));
  // The bounding box is the room, x in [-4, 4], y in [0, 3], z in [-5, 5].
  const auto [lo, hi] = mesh_bounds(m);
  EXPECT_EQ(lo, glm::vec3(-4, 0, -5));
  EXPECT_EQ(hi, glm::vec3(4, 3, 5));
}

TEST(BuiltinScenes, RoomIsClosedAndShowsSeveralObjects) {
  // From inside a closed room every pixel ray hits something, at every time.
  const BuiltinScene s = make_builtin("room");
  CameraSpec c = s.camera;
  c.width = 32;
  c.height = 24;
  const auto tris = to_gpu_triangles(s.mesh);
  for (double tau : {0.0, c.duration / 2, c.duration}) {
    const gpu::View v = make_gpu_view(view_frame_at(c, tau), c);
    std::vector<gpu::Hit> hits(c.width * c.height);
    reference_cast_frame(tris, v, hits, 2);
    std::set<std::string> seen;
    for (const gpu::Hit& h : hits) {
      ASSERT_GE(h.prim, 0) << "tau " << tau;
      seen.insert(s.mesh.object_names[s.mesh.triangle_object[h.prim]]);
    }
    EXPECT_GE(seen.size(), 5u) << "tau " << tau;
    EXPECT_TRUE(seen.count("table") && seen.count("floor")) << "tau " << tau;
  }
}

TEST(BuiltinScenes, Spheres) {
  const BuiltinScene s = make_builtin("spheres?n=4");
  // 16 segments x 8 rings: 2 + 7 * 16 vertices and 2 * 16 * 7 triangles per sphere.
  EXPECT_EQ(s.mesh.vertices.size(), 4u * 114);
  EXPECT_EQ(s.mesh.triangles.size(), 4u * 224);
  EXPECT_EQ(s.mesh.object_names,
            (std::vector<std::string>{"sphere_0", "sphere_1", "sphere_2", "sphere_3"}));
  for (std::size_t i = 0; i < s.mesh.triangles.size(); ++i)
    EXPECT_EQ(s.mesh.triangle_object[i], i / 224);
  // Vertices are shared: each is used by some triangle.
  std::vector<bool> used(s.mesh.vertices.size());
  for (const auto& t : s.mesh.triangles) used[t.x] = used[t.y] = used[t.z] = true;
  EXPECT_TRUE(std::all_of(used.begin(), used.end(), [](bool u) { return u; }));
  // One sphere sits at the origin under the camera's centre pixel.
  const BuiltinScene one = make_builtin("spheres?n=1");
  const glm::uvec2 px[] = {{one.camera.width / 2, one.camera.height / 2}};
  gpu::Hit hit[1];
  reference_cast_pixels(to_gpu_triangles(one.mesh),
                        make_gpu_view(view_frame_at(one.camera, 0), one.camera), px, hit);
  EXPECT_EQ(hit[0].prim >= 0, true);
}

TEST(BuiltinScenes, SpheresDefaultIsLarge) {
  const BuiltinScene s = make_builtin("spheres");
  EXPECT_EQ(s.mesh.triangles.size(), 1000u * 224);
  EXPECT_EQ(s.mesh.object_names.size(), 1000u);
  EXPECT_EQ(s.mesh.object_names.back(), "sphere_999");
  EXPECT_EQ(mesh_hash(s.mesh), mesh_hash(make_builtin("spheres?n=1000").mesh));
}

TEST(BuiltinScenes, Deterministic) {
  for (const char* name : {"room", "tri", "spheres?n=17"}) {
    const BuiltinScene a = make_builtin(name), b = make_builtin(name);
    EXPECT_EQ(a.mesh.vertices, b.mesh.vertices) << name;
    EXPECT_EQ(a.mesh.triangles, b.mesh.triangles) << name;
    EXPECT_EQ(mesh_hash(a.mesh), mesh_hash(b.mesh)) << name;
    EXPECT_EQ(camera_to_json(a.camera), camera_to_json(b.camera)) << name;
  }
  EXPECT_NE(mesh_hash(make_builtin("spheres?n=17").mesh),
            mesh_hash(make_builtin("spheres?n=16").mesh));
}

TEST(BuiltinScenes, BadNamesAndParameters) {
  for (const char* bad :
       {"rooms", "", "spheres?n=0", "spheres?n=100001", "spheres?n=abc",
        "spheres?n=", "spheres?n=-3", "spheres?m=3", "spheres?n=2&x=1", "room?n=2", "tri?"}) {
    std::string msg = error_of<InputError>([&] { make_builtin(bad); });
    EXPECT_NE(msg.find("room"), std::string::npos) << bad << ": " << msg;
    EXPECT_NE(msg.find("spheres"), std::string::npos) << bad << ": " << msg;
  }
  EXPECT_NE(error_of<InputError>([] { make_builtin("nosuch"); }).find("nosuch"), std::string::npos);
}

}  // namespace
}  // namespace vkpick
