// glTF input: one scene these tests write (a node hierarchy with translation, scale,
// rotation and matrix transforms; indexed u8/u16/u32 and non-indexed primitives; a
// strided accessor; a lines primitive; a node outside the scene) stored as .gltf with a
// data URI, .gltf with an external .bin, and .glb, all read back to the same triangles in
// node traversal order; then the refusals.
#include <gtest/gtest.h>

#include <fstream>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "format_test_support.h"
#include "load/mesh_readers.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

using nlohmann::json;

struct Written {
  json gltf;
  std::string bin;
  std::vector<Tri> want;  // expected triangles, traversal order
  std::vector<std::string> objects;
  std::vector<std::uint32_t> triangle_object;
};

std::vector<std::uint32_t> fan_indices(const PolygonMesh& p) {
  std::vector<std::uint32_t> out;
  for (const auto& f : p.faces)
    for (std::size_t i = 1; i + 1 < f.size(); ++i) out.insert(out.end(), {f[0], f[i], f[i + 1]});
  return out;
}

std::vector<Tri> transformed(const std::vector<Tri>& tris, const glm::dmat4& m) {
  std::vector<Tri> out;
  for (const Tri& t : tris) {
    Tri r;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec4 w = m * glm::dvec4(glm::dvec3(t[k]), 1.0);
      r[k] = glm::vec3(static_cast<float>(w.x), static_cast<float>(w.y), static_cast<float>(w.z));
    }
    out.push_back(r);
  }
  return out;
}

Written write_scene() {
  Written w;
  const PolygonMesh p = reference_polygons();
  const std::vector<Tri> fan = fan_triangles(p);
  const std::vector<std::uint32_t> idx = fan_indices(p);
  json views = json::array(), accessors = json::array();
  auto add_view = [&](const std::string& bytes, int stride) {
    while (w.bin.size() % 4) w.bin.push_back('\0');
    json v = {{"buffer", 0}, {"byteOffset", w.bin.size()}, {"byteLength", bytes.size()}};
    if (stride) v["byteStride"] = stride;
    w.bin += bytes;
    views.push_back(v);
    return static_cast<int>(views.size() - 1);
  };
  auto add_accessor = [&](int view, int component, std::size_t count, const char* type) {
    accessors.push_back(
        {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}});
    return static_cast<int>(accessors.size() - 1);
  };
  auto positions = [&](const std::vector<glm::vec3>& vs, int stride) {
    std::string b;
    for (const glm::vec3& v : vs) {
      for (int c = 0; c < 3; ++c) put<float>(b, v[c]);
      for (int pad = 12; pad < stride; pad += 4) put<float>(b, -99.0f);
    }
    return add_accessor(add_view(b, stride), 5126, vs.size(), "VEC3");
  };
  auto indices = [&](int component) {
    std::string b;
    for (std::uint32_t i : idx) {
      if (component == 5121)
        put<std::uint8_t>(b, static_cast<std::uint8_t>(i));
      else if (component == 5123)
        put<std::uint16_t>(b, static_cast<std::uint16_t>(i));
      else
        put<std::uint32_t>(b, i);
    }
    return add_accessor(add_view(b, 0), component, idx.size(), "SCALAR");
  };
  std::vector<glm::vec3> soup;
  for (const Tri& t : fan) soup.insert(soup.end(), t.begin(), t.end());

  const int pos_a = positions(p.vertices, 0);
  const int pos_strided = positions(p.vertices, 16);
  const int pos_soup = positions(soup, 0);
  const json mesh0 = {
      {"name", "first mesh"},
      {"primitives",
       {{{"attributes", {{"POSITION", pos_a}}}, {"indices", indices(5123)}, {"mode", 4}},
        {{"attributes", {{"POSITION", pos_soup}}}}}}};
  const json mesh1 = {
      {"name", "meshname"},
      {"primitives", {{{"attributes", {{"POSITION", pos_strided}}}, {"indices", indices(5125)}}}}};
  const json mesh2 = {{"primitives",
                       {{{"attributes", {{"POSITION", pos_a}}}, {"mode", 1}},
                        {{"attributes", {{"POSITION", pos_a}}}, {"indices", indices(5121)}}}}};
  const double s = std::sqrt(0.5);
  json nodes = json::array();
  nodes.push_back({{"name", "root"}, {"translation", {1, 2, 3}}, {"children", {1, 2}}});
  nodes.push_back({{"name", "scaled"}, {"scale", {2, 2, 2}}, {"mesh", 0}});
  nodes.push_back({{"mesh", 1},
                   {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 10, 0, 0, 1}},
                   {"children", {3}}});
  nodes.push_back({{"mesh", 2},
                   {"rotation", {0, 0, s, s}},
                   {"translation", {0, 0.5, 0}},
                   {"scale", {1, 3, 1}}});
  nodes.push_back({{"name", "not in the scene"}, {"mesh", 0}});
  w.gltf = {{"asset", {{"version", "2.0"}, {"generator", "vkpick tests"}}},
            {"scene", 0},
            {"scenes", {{{"nodes", {0}}}}},
            {"nodes", nodes},
            {"meshes", {mesh0, mesh1, mesh2}},
            {"accessors", accessors},
            {"bufferViews", views},
            {"buffers", {{{"byteLength", w.bin.size()}}}}};

  const glm::dmat4 root = glm::translate(glm::dmat4(1.0), glm::dvec3(1, 2, 3));
  const glm::dmat4 scaled = root * glm::scale(glm::dmat4(1.0), glm::dvec3(2, 2, 2));
  const glm::dmat4 n2 = root * glm::translate(glm::dmat4(1.0), glm::dvec3(10, 0, 0));
  const glm::dmat4 n3 = n2 * glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0.5, 0)) *
                        glm::mat4_cast(glm::dquat(s, 0, 0, s)) *
                        glm::scale(glm::dmat4(1.0), glm::dvec3(1, 3, 1));
  auto append = [&](const std::vector<Tri>& tris, std::uint32_t object) {
    w.want.insert(w.want.end(), tris.begin(), tris.end());
    w.triangle_object.insert(w.triangle_object.end(), tris.size(), object);
  };
  append(transformed(fan, scaled), 0);  // node 1, primitive 0 (indexed)
  append(transformed(fan, scaled), 0);  // node 1, primitive 1 (not indexed)
  append(transformed(fan, n2), 1);      // node 2
  append(transformed(fan, n3), 2);      // node 3 (its lines primitive skipped)
  w.objects = {"scaled", "meshname", "node 3"};
  return w;
}

std::string data_uri_gltf(Written w) {
  w.gltf["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(w.bin);
  return w.gltf.dump();
}

std::string glb(const Written& w) {
  std::string j = w.gltf.dump();
  while (j.size() % 4) j.push_back(' ');
  std::string bin = w.bin;
  while (bin.size() % 4) bin.push_back('\0');
  std::string out = "glTF";
  put<std::uint32_t>(out, 2);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(12 + 8 + j.size() + 8 + bin.size()));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(j.size()));
  put<std::uint32_t>(out, 0x4E4F534Au);  // JSON
  out += j;
  put<std::uint32_t>(out, static_cast<std::uint32_t>(bin.size()));
  put<std::uint32_t>(out, 0x004E4942u);  // BIN
  return out + bin;
}

void expect_scene(const Mesh& m, const Written& w) {
  expect_same_triangles(m, w.want);
  EXPECT_EQ(m.object_names, w.objects);
  EXPECT_EQ(m.triangle_object, w.triangle_object);
}

TEST(GltfFormat, RoundTripDataUri) {
  const Written w = write_scene();
  TempFile f("scene.gltf", data_uri_gltf(w));
  expect_scene(load_gltf(f.path()), w);
  expect_scene(parse_gltf(data_uri_gltf(w), "mem.gltf", false, ""), w);
}

TEST(GltfFormat, RoundTripExternalBuffer) {
  Written w = write_scene();
  w.gltf["buffers"][0]["uri"] = "scene.bin";
  TempFile f("scene.gltf", w.gltf.dump());
  std::ofstream(std::filesystem::path(f.dir()) / "scene.bin", std::ios::binary) << w.bin;
  expect_scene(load_gltf(f.path()), w);
}

TEST(GltfFormat, RoundTripGlb) {
  const Written w = write_scene();
  TempFile f("scene.glb", glb(w));
  expect_scene(load_gltf(f.path()), w);
}

TEST(GltfFormat, WithoutScenesEveryRootNodeInIndexOrder) {
  Written w = write_scene();
  w.gltf.erase("scene");
  w.gltf.erase("scenes");
  const Mesh m = parse_gltf(data_uri_gltf(w), "noscene.gltf", false, "");
  // Node 0's subtree (w.want, as with the scene), then node 4 (a root outside any scene),
  // untransformed.
  const std::vector<Tri> fan = fan_triangles(reference_polygons());
  std::vector<Tri> want = w.want;
  want.insert(want.end(), fan.begin(), fan.end());
  want.insert(want.end(), fan.begin(), fan.end());
  expect_same_triangles(m, want);
  EXPECT_EQ(m.object_names.back(), "not in the scene");
}

void expect_refused(const Written& w, const std::string& words, bool binary = false) {
  expect_input_error(
      [&] { parse_gltf(binary ? glb(w) : data_uri_gltf(w), "bad.gltf", binary, ""); }, "bad.gltf",
      words);
}

TEST(GltfFormat, Refusals) {
  {
    Written w = write_scene();
    w.gltf["nodes"][3]["children"] = {0};
    expect_refused(w, "reached twice");
  }
  {
    Written w = write_scene();
    w.gltf["nodes"][0]["children"] = {1, 7};
    expect_refused(w, "node index 7 is out of range");
  }
  {
    Written w = write_scene();
    w.gltf["accessors"][0]["count"] = 1000000;
    expect_refused(w, "reach past the end of its buffer view");
  }
  {
    Written w = write_scene();
    w.gltf["accessors"][0]["count"] = 4611686018427387904ull;
    expect_refused(w, "reach past the end");
  }
  {
    Written w = write_scene();
    w.gltf["bufferViews"][0]["byteLength"] = 1u << 30;
    expect_refused(w, "bad.gltf");  // tinygltf or the range check: either way refused
  }
  {
    Written w = write_scene();
    w.gltf["extensionsUsed"] = {"KHR_draco_mesh_compression"};
    w.gltf["extensionsRequired"] = {"KHR_draco_mesh_compression"};
    expect_refused(w, "requires the glTF extension KHR_draco_mesh_compression");
  }
  {
    Written w = write_scene();
    w.gltf["meshes"][0]["primitives"][0]["mode"] = 5;
    expect_refused(w, "mode 5 is not supported");
  }
  {
    Written w = write_scene();
    w.gltf["meshes"][0]["primitives"][1]["attributes"] = json::object();
    expect_refused(w, "no POSITION");
  }
  {
    Written w = write_scene();
    std::string bin = w.bin;
    // Index 200 in the u16 index buffer (view 3), beyond the 11 positions.
    const std::size_t at = w.gltf["bufferViews"][3]["byteOffset"].get<std::size_t>();
    w.bin[at] = static_cast<char>(200);
    expect_refused(w, "index 200 is out of range (11 positions)");
  }
  {
    Written w = write_scene();
    json deep = json::array();
    for (int i = 0; i < 100; ++i) deep = json::array({deep});
    w.gltf["extras"] = deep;
    expect_refused(w, "nested deeper than 64");
  }
  {
    Written w = write_scene();
    w.gltf["buffers"][0]["uri"] = "scene.bin";
    try {
      parse_gltf(w.gltf.dump(), "bad.gltf", false, "");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.gltf: invalid glTF"), std::string::npos)
          << e.what();
    }
  }
  {
    Written w = write_scene();
    std::string g = glb(w);
    g[12] = '\x7f';  // JSON chunk length past the end
    try {
      parse_gltf(g, "bad.glb", true, "");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.glb"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace vkpick::test
