#include "load/mesh_readers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "base/errors.h"
#include "test_support.h"

namespace vkpick {
namespace {

using test::error_of;
using test::expect_triangles;

const char* kSquare = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

TEST(ObjReader, PentagonFanOrder) {
  Mesh m = parse_obj("v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\nf 1 2 3 4 5\n", "p.obj");
  expect_triangles(m, {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}});
  EXPECT_EQ(m.vertices.size(), 5u);
  EXPECT_EQ(m.vertices[2], glm::vec3(3, 1, 0));
  EXPECT_EQ(m.source, "p.obj");
  EXPECT_EQ(m.object_names, std::vector<std::string>{"default"});
  EXPECT_EQ(m.triangle_object, (std::vector<std::uint32_t>{0, 0, 0}));
}

TEST(ObjReader, NegativeIndicesCountBackFromTheVerticesSoFar) {
  Mesh m = parse_obj(std::string(kSquare) +
                         "f -4 -3 -2 -1\n"
                         "v 5 5 5\nv 6 5 5\n"
                         "f -1 -2 -6\n"
                         "f 1 -1 3\n",
                     "n.obj");
  expect_triangles(m, {{0, 1, 2}, {0, 2, 3}, {5, 4, 0}, {0, 5, 2}});
}

TEST(ObjReader, FaceTokenForms) {
  Mesh m = parse_obj(std::string(kSquare) +
                         "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
                         "f 1/1 2/2 3/3\n"
                         "f 1//1 3//1 4//1\n"
                         "f 4/3/1 3/2/1 2/1/1\n"
                         "f -4/-3 -3/-2/-1 -2//-1\n",
                     "t.obj");
  expect_triangles(m, {{0, 1, 2}, {0, 2, 3}, {3, 2, 1}, {0, 1, 2}});
}

TEST(ObjReader, ObjectsAndGroups) {
  Mesh m = parse_obj(std::string(kSquare) +
                         "f 1 2 3\n"  // tri 0: before any name -> default (0)
                         "o table\n"
                         "f 1 2 3 4\n"      // tris 1, 2: table (1)
                         "g floor tiles\n"  // the first name token
                         "f 1 2 3\n"        // tri 3: floor (2)
                         "o table\n"
                         "f 2 3 4\n"  // tri 4: table again (1)
                         "g\n"
                         "f 1 3 4\n"  // tri 5: default again (0)
                         "g empty\n"  // never gets a triangle, so no id
                         "g lamp\n"
                         "f 1 2 4\n",  // tri 6: lamp (3)
                     "o.obj");
  EXPECT_EQ(m.object_names, (std::vector<std::string>{"default", "table", "floor", "lamp"}));
  EXPECT_EQ(m.triangle_object, (std::vector<std::uint32_t>{0, 1, 1, 2, 1, 0, 3}));
}

TEST(ObjReader, FirstNamedObjectIsZero) {
  Mesh m = parse_obj(std::string("o square\n") + kSquare + "f 1 2 3 4\n", "s.obj");
  EXPECT_EQ(m.object_names, std::vector<std::string>{"square"});
  EXPECT_EQ(m.triangle_object, (std::vector<std::uint32_t>{0, 0}));
}

TEST(ObjReader, IgnoredStatementsCommentsAndWhitespace) {
  Mesh m = parse_obj(
      "# a comment\n"
      "mtllib scene.mtl\n"
      "\n"
      "   \t\n"
      "v\t0 0 0   # trailing comment\n"
      "v  +1.5 0 0 1.0\n"         // leading '+' and an ignored w
      "v 0 1e-2 0 0.5 0.5 0.5\n"  // x y z r g b
      "v 1e-50 0 -0\n"            // underflow reads as zero
      "vt 0.5 0.5\nvn 0 0 1\nvp 0.1\n"
      "s off\ns 1\nusemtl red\n"
      "l 1 2\np 1\n"
      "f 1 2 3\n",
      "i.obj");
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.vertices[1], glm::vec3(1.5f, 0, 0));
  EXPECT_EQ(m.vertices[2], glm::vec3(0, 0.01f, 0));
  EXPECT_EQ(m.vertices[3], glm::vec3(0, 0, 0));
}

TEST(ObjReader, Crlf) {
  Mesh m = parse_obj("o a\r\nv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n", "c.obj");
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.object_names, std::vector<std::string>{"a"});  // no '\r' in the name
  EXPECT_EQ(m.vertices[1], glm::vec3(1, 0, 0));
  // Line numbers still count CRLF lines.
  std::string msg = error_of<InputError>(
      [] { parse_obj("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 7\r\n", "c.obj"); });
  EXPECT_EQ(msg.rfind("c.obj:4: ", 0), 0u) << msg;
  // No final newline.
  EXPECT_EQ(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3", "x").triangles.size(), 1u);
}

struct BadObj {
  const char* text;
  const char* prefix;  // "NAME:LINE: "
  const char* word;    // a word the message must contain
};

TEST(ObjReader, ErrorsNameTheLine) {
  const BadObj cases[] = {
      {"v 1 2\nf 1 1 1\n", "bad.obj:1: ", "vertex"},
      {"v 1 2 3 4 5\n", "bad.obj:1: ", "vertex"},
      {"v 1 2 3 4 5 6 7 8\n", "bad.obj:1: ", "vertex"},
      {"v 1 x 3\n", "bad.obj:1: ", "'x'"},
      {"v 1 2 3.0.0\n", "bad.obj:1: ", "3.0.0"},
      {"v 1 2 ++3\n", "bad.obj:1: ", "++3"},
      {"v 0 0 nan\n", "bad.obj:1: ", "non-finite"},
      {"v 0 0 inf\n", "bad.obj:1: ", "non-finite"},
      {"v 0 0 -infinity\n", "bad.obj:1: ", "non-finite"},
      {"v 0 0 1e39\n", "bad.obj:1: ", "float range"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "bad.obj:4: ", "at least 3"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf\n", "bad.obj:4: ", "at least 3"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "bad.obj:4: ", "'x'"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "bad.obj:4: ", "4"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "bad.obj:4: ", "0"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "bad.obj:4: ", "-4"},
      {"v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n", "bad.obj:3: ", "out of range"},  // no forward refs
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", "bad.obj:4: ", "1/1/1/1"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", "bad.obj:4: ", "texture"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1// 2 3\n", "bad.obj:4: ", "normal"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf /1 2 3\n", "bad.obj:4: ", "vertex"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/x 2 3\n", "bad.obj:4: ", "texture"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1.5 2 3\n", "bad.obj:4: ", "1.5"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/0 2 3\n", "bad.obj:4: ", "0"},
      {"v 0 0 0\nbogus line\n", "bad.obj:2: ", "bogus"},
      {"v 0 0 0\n\n\ncurv 0 1 1 2\n", "bad.obj:4: ", "curv"},
  };
  for (const BadObj& c : cases) {
    std::string msg = error_of<InputError>([&] { parse_obj(c.text, "bad.obj"); });
    EXPECT_EQ(msg.rfind(c.prefix, 0), 0u) << c.text << "-> " << msg;
    EXPECT_NE(msg.find(c.word), std::string::npos) << c.text << "-> " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(ObjReader, EmptyMeshIsAnError) {
  for (const char* text : {"", "# nothing\nv 0 0 0\n", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n"}) {
    std::string msg = error_of<InputError>([&] { parse_obj(text, "e.obj"); });
    EXPECT_NE(msg.find("e.obj"), std::string::npos) << msg;
    EXPECT_NE(msg.find("no triangles"), std::string::npos) << msg;
  }
}

TEST(ObjReader, FileErrors) {
  std::string msg = error_of<InputError>([] { load_obj("/nonexistent/nope.obj"); });
  EXPECT_NE(msg.find("/nonexistent/nope.obj"), std::string::npos) << msg;
  test::TempFile f("x.obj", "v 0 0 0\n");
  msg = error_of<InputError>([&] { load_obj(f.dir()); });
  EXPECT_NE(msg.find(f.dir()), std::string::npos) << msg;
  test::TempFile bad("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  msg = error_of<InputError>([&] { load_obj(bad.path()); });
  EXPECT_EQ(msg.rfind(bad.path() + ":4: ", 0), 0u) << msg;
  test::TempFile good("good.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  Mesh m = load_obj(good.path());
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.source, good.path());
}

// The real meshes, with the counts of ../shared/meshes/README.md.
struct RealMesh {
  const char* file;
  std::size_t vertices, triangles;
  glm::vec3 lo, hi;  // bounding box of all vertices, as the README states it
};

TEST(ObjReader, RealMeshCounts) {
  const RealMesh meshes[] = {
      {"stanford-bunny.obj",
       35947,
       69451,
       {-0.09469f, 0.032987f, -0.061874f},
       {0.061009f, 0.187321f, 0.0588f}},
      {"armadillo-50k.obj",
       25002,
       50000,
       {-63.5005f, -54.2017f, -57.7042f},
       {63.5176f, 97.1075f, 57.7187f}},
      {"spot_triangulated.obj",
       2930,
       5856,
       {-0.471552f, -0.736784f, -0.668909f},
       {0.471552f, 0.953646f, 1.049f}},
      {"teapot.obj", 3644, 6320, {-3, 0, -2}, {3.434f, 3.15f, 2}},
      {"suzanne.obj", 507, 968, {-3.86125f, 0.267311f, 3.25233f}, {-1.12688f, 2.23606f, 4.95545f}},
      {"CornellBox-Sphere.obj", 1116, 2188, {-1.02f, 0, -1.04f}, {1, 1.59f, 0.99f}},
  };
  bool any = false;
  for (const RealMesh& r : meshes) {
    const auto path = test::shared_mesh(r.file);
    if (path.empty()) {
      EXPECT_FALSE(test::in_ci()) << r.file << " is missing from ../shared/meshes";
      continue;
    }
    any = true;
    const Mesh m = load_obj(path.string());
    EXPECT_EQ(m.vertices.size(), r.vertices) << r.file;
    EXPECT_EQ(m.triangles.size(), r.triangles) << r.file;
    const auto [lo, hi] = mesh_bounds(m);
    EXPECT_VEC3_NEAR(lo, r.lo, 1e-4f * (1 + glm::length(r.lo))) << r.file;
    EXPECT_VEC3_NEAR(hi, r.hi, 1e-4f * (1 + glm::length(r.hi))) << r.file;
    std::size_t zero_area = 0;
    for (const auto& t : to_gpu_triangles(m)) zero_area += t.v0.w == 0.0f;
    EXPECT_EQ(zero_area, 0u) << r.file;
    EXPECT_NO_THROW(validate_mesh(m)) << r.file;
  }
  if (!any) VKPICK_SKIP() << "../shared/meshes is absent";
}

TEST(ObjReader, CornellBoxObjectsFollowTheFile) {
  VKPICK_REQUIRE_MESH(path, "CornellBox-Original.obj");
  const Mesh m = load_obj(path.string());
  EXPECT_EQ(m.vertices.size(), 72u);
  ASSERT_EQ(m.triangles.size(), 36u);
  // The file names each box after its faces ("g shortBox" follows the short box), so the
  // short box's 6 quads land in leftWall and the tall box's in shortBox; "g tallBox" has
  // no faces after it and takes no id.
  EXPECT_EQ(m.object_names, (std::vector<std::string>{"floor", "ceiling", "backWall", "rightWall",
                                                      "leftWall", "shortBox", "light"}));
  const std::size_t per_object[] = {2, 2, 2, 2, 14, 12, 2};
  std::vector<std::size_t> counts(m.object_names.size());
  for (std::uint32_t o : m.triangle_object) ++counts.at(o);
  for (std::size_t i = 0; i < counts.size(); ++i) EXPECT_EQ(counts[i], per_object[i]) << i;
  // The floor quad "f -4 -3 -2 -1" after vertices 1..4 is (0,1,2), (0,2,3).
  EXPECT_EQ(m.triangles[0], glm::uvec3(0, 1, 2));
  EXPECT_EQ(m.triangles[1], glm::uvec3(0, 2, 3));
  EXPECT_EQ(m.vertices[0], glm::vec3(-1.01f, 0, 0.99f));
}

// The real bunny against the test's own reading of its text: the vertex count, the first
// and last vertex as written, and the triangles (all of its faces are triangles) in order.
TEST(ObjReader, ReadsTheRealBunnyAsWritten) {
  VKPICK_REQUIRE_MESH(path, "stanford-bunny.obj");
  std::ifstream in(path);
  std::vector<glm::vec3> vertices;
  std::vector<glm::uvec3> faces;
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    std::string tag;
    fields >> tag;
    if (tag == "v") {
      glm::vec3 v;
      fields >> v.x >> v.y >> v.z;
      vertices.push_back(v);
    } else if (tag == "f") {
      glm::uvec3 f;
      fields >> f.x >> f.y >> f.z;
      faces.push_back(f - 1u);
    }
  }
  ASSERT_EQ(vertices.size(), 35947u);
  ASSERT_EQ(faces.size(), 69451u);
  const Mesh m = load_obj(path.string());
  EXPECT_EQ(m.vertices.size(), vertices.size());
  EXPECT_EQ(m.vertices.front(), glm::vec3(-0.037830f, 0.127940f, 0.004475f));
  EXPECT_EQ(m.vertices, vertices);
  EXPECT_EQ(m.triangles, faces);
}

}  // namespace
}  // namespace vkpick
