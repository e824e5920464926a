#include "io/mesh_readers.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

// tinygltf: no image decoding (images never change what a ray hits) and no external
// image files; the JSON library is the system's nlohmann-json, included by tiny_gltf.h.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include "core/errors.h"
#include "io/json_input.h"
#include "io/mesh_io.h"

namespace vkpick {
namespace {

// tinygltf converts "extras" to its own Value type recursively, so deeply nested JSON
// would exhaust the stack; glTF itself never nests deeper than a handful of levels. The
// limit is the reader's own, wider than kMaxJsonNesting (the rule for camera files and
// requests).
constexpr std::size_t kMaxGltfNesting = 64;

// tinygltf's message on one line, escaped (it may quote the file: buffer URIs, JSON).
std::string one_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ';';
  return printable(s.size() > 300 ? s.substr(0, 297) + "..." : s);
}

// External buffer files go through read_mesh_file (size checked against the host budget);
// with no base folder there are no files to read.
struct FsContext {
  bool allow_files;
};

bool fs_file_exists(const std::string& path, void* user) {
  const auto* ctx = static_cast<const FsContext*>(user);
  std::error_code ec;
  return ctx->allow_files && std::filesystem::is_regular_file(path, ec);
}

std::string fs_expand(const std::string& path, void*) { return path; }

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path,
             void* user) {
  const auto* ctx = static_cast<const FsContext*>(user);
  if (!ctx->allow_files) {
    if (err) *err += "external file '" + path + "' is not allowed here";
    return false;
  }
  try {
    const std::string bytes = read_mesh_file(path);
    out->assign(bytes.begin(), bytes.end());
    return true;
  } catch (const InputError& e) {
    if (err) *err += e.what();
    return false;
  }
}

bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "writing is not supported";
  return false;
}

bool ignore_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                  const unsigned char*, int, void*) {
  return true;
}

// The bytes of one accessor, every range checked.
struct AccessorView {
  const unsigned char* data = nullptr;
  std::uint64_t stride = 0;
  std::uint64_t count = 0;
  int component_type = 0;
};

class SceneReader {
 public:
  SceneReader(const tinygltf::Model& model, const std::string& name)
      : m_(model), name_(name), mesh_(name) {}

  Mesh run() {
    // A required extension changes what the data means (Draco compression, quantized
    // positions...); reading the file without it would give wrong triangles.
    for (const std::string& ext : m_.extensionsRequired)
      fail("requires the glTF extension " + printable(ext) + ", which vkpick does not support");
    collect_instances();
    // Instancing lets a small file name a huge scene: count before allocating.
    std::uint64_t vertices = 0, triangles = 0;
    for (const Instance& inst : instances_)
      for (const tinygltf::Primitive& prim : m_.meshes[static_cast<std::size_t>(m_.nodes[inst.node].mesh)].primitives) {
        Counts c = count(prim, inst.node);
        vertices = sat_add(vertices, c.vertices);
        triangles = sat_add(triangles, c.triangles);
      }
    check_host_memory(name_, vertices, triangles);
    if (vertices > UINT32_MAX) fail(std::to_string(vertices) + " vertices; at most 2^32 - 1 fit");
    mesh_.reserve(vertices, triangles);
    for (const Instance& inst : instances_) emit(inst);
    return std::move(mesh_).finish();
  }

 private:
  struct Instance {
    std::size_t node;
    glm::dmat4 world;
  };
  struct Counts {
    std::uint64_t vertices = 0, triangles = 0;
  };

  [[noreturn]] void fail(const std::string& msg) const { throw InputError(name_ + ": " + msg); }

  glm::dmat4 local_matrix(const tinygltf::Node& n, std::size_t index) const {
    const std::string what = "node " + std::to_string(index);
    if (!n.matrix.empty()) {
      if (n.matrix.size() != 16) fail(what + ": matrix needs 16 numbers");
      if (!n.translation.empty() || !n.rotation.empty() || !n.scale.empty())
        fail(what + ": has both matrix and translation/rotation/scale");
      glm::dmat4 m = glm::make_mat4(n.matrix.data());  // glTF and GLM are column-major
      return m;
    }
    glm::dmat4 t(1.0), r(1.0), s(1.0);
    if (!n.translation.empty()) {
      if (n.translation.size() != 3) fail(what + ": translation needs 3 numbers");
      t = glm::translate(glm::dmat4(1.0), glm::dvec3(n.translation[0], n.translation[1], n.translation[2]));
    }
    if (!n.rotation.empty()) {
      if (n.rotation.size() != 4) fail(what + ": rotation needs 4 numbers (x, y, z, w)");
      r = glm::mat4_cast(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
    }
    if (!n.scale.empty()) {
      if (n.scale.size() != 3) fail(what + ": scale needs 3 numbers");
      s = glm::scale(glm::dmat4(1.0), glm::dvec3(n.scale[0], n.scale[1], n.scale[2]));
    }
    return t * r * s;
  }

  // Depth-first pre-order with an explicit stack (a long chain of nodes must not
  // exhaust the call stack); each node at most once.
  void collect_instances() {
    std::vector<int> roots;
    if (!m_.scenes.empty()) {
      const int s = m_.defaultScene >= 0 ? m_.defaultScene : 0;
      if (static_cast<std::size_t>(s) >= m_.scenes.size())
        fail("scene " + std::to_string(s) + " does not exist (" + std::to_string(m_.scenes.size()) + " scenes)");
      roots = m_.scenes[static_cast<std::size_t>(s)].nodes;
    } else {
      std::vector<bool> is_child(m_.nodes.size(), false);
      for (const tinygltf::Node& n : m_.nodes)
        for (int c : n.children)
          if (c >= 0 && static_cast<std::size_t>(c) < m_.nodes.size()) is_child[static_cast<std::size_t>(c)] = true;
      for (std::size_t i = 0; i < m_.nodes.size(); ++i)
        if (!is_child[i]) roots.push_back(static_cast<int>(i));
    }
    std::vector<bool> seen(m_.nodes.size(), false);
    std::vector<std::pair<int, glm::dmat4>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
    while (!stack.empty()) {
      auto [index, parent] = stack.back();
      stack.pop_back();
      if (index < 0 || static_cast<std::size_t>(index) >= m_.nodes.size())
        fail("node index " + std::to_string(index) + " is out of range (" + std::to_string(m_.nodes.size()) + " nodes)");
      const auto i = static_cast<std::size_t>(index);
      if (seen[i]) fail("node " + std::to_string(i) + " is reached twice (a cycle, or two parents)");
      seen[i] = true;
      const tinygltf::Node& n = m_.nodes[i];
      const glm::dmat4 world = parent * local_matrix(n, i);
      if (n.mesh >= 0) {
        if (static_cast<std::size_t>(n.mesh) >= m_.meshes.size())
          fail("node " + std::to_string(i) + " uses mesh " + std::to_string(n.mesh) + " of " + std::to_string(m_.meshes.size()));
        instances_.push_back({i, world});
      } else if (n.mesh < -1) {
        fail("node " + std::to_string(i) + " has mesh index " + std::to_string(n.mesh));
      }
      for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.emplace_back(*c, world);
    }
  }

  AccessorView accessor(int index, const std::string& what, int want_type) const {
    if (index < 0 || static_cast<std::size_t>(index) >= m_.accessors.size())
      fail(what + ": accessor " + std::to_string(index) + " of " + std::to_string(m_.accessors.size()));
    const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(index)];
    const std::string where = what + " (accessor " + std::to_string(index) + ")";
    if (a.sparse.isSparse) fail(where + ": sparse accessors are not supported");
    if (a.type != want_type) fail(where + ": wrong accessor type");
    if (a.bufferView < 0 || static_cast<std::size_t>(a.bufferView) >= m_.bufferViews.size())
      fail(where + ": bufferView " + std::to_string(a.bufferView) + " of " + std::to_string(m_.bufferViews.size()));
    const tinygltf::BufferView& v = m_.bufferViews[static_cast<std::size_t>(a.bufferView)];
    if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= m_.buffers.size())
      fail(where + ": buffer " + std::to_string(v.buffer) + " of " + std::to_string(m_.buffers.size()));
    const std::vector<unsigned char>& buf = m_.buffers[static_cast<std::size_t>(v.buffer)].data;
    const std::uint64_t view_off = v.byteOffset, view_len = v.byteLength;
    if (view_off > buf.size() || view_len > buf.size() - view_off)
      fail(where + ": its buffer view reaches past the end of its buffer");
    std::uint64_t component = 0;
    switch (a.componentType) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: component = 1; break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: component = 2; break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      case TINYGLTF_COMPONENT_TYPE_FLOAT: component = 4; break;
      default: fail(where + ": unsupported component type " + std::to_string(a.componentType));
    }
    const std::uint64_t elem = component * (want_type == TINYGLTF_TYPE_VEC3 ? 3 : 1);
    const std::uint64_t stride = v.byteStride ? v.byteStride : elem;
    if (stride < elem) fail(where + ": byteStride is smaller than an element");
    const std::uint64_t off = a.byteOffset, count = a.count;
    if (count > 0) {
      // off + (count - 1) * stride + elem <= view_len, without overflow.
      if (off > view_len || elem > view_len - off ||
          (count - 1) > (view_len - off - elem) / stride)
        fail(where + ": " + std::to_string(count) + " elements reach past the end of its buffer view");
    }
    return {buf.data() + view_off + off, stride, count, a.componentType};
  }

  struct PrimitiveData {
    bool skip = false;
    AccessorView positions;
    bool indexed = false;
    AccessorView indices;
    std::uint64_t triangles = 0;
  };

  PrimitiveData primitive(const tinygltf::Primitive& p, std::size_t node) const {
    const std::string what = "node " + std::to_string(node) + " primitive";
    PrimitiveData d;
    if (p.mode == TINYGLTF_MODE_POINTS || p.mode == TINYGLTF_MODE_LINE ||
        p.mode == TINYGLTF_MODE_LINE_LOOP || p.mode == TINYGLTF_MODE_LINE_STRIP) {
      d.skip = true;  // no area: never hit
      return d;
    }
    if (p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != -1)
      fail(what + ": mode " + std::to_string(p.mode) + " is not supported (only TRIANGLES)");
    const auto pos = p.attributes.find("POSITION");
    if (pos == p.attributes.end()) fail(what + ": no POSITION attribute");
    d.positions = accessor(pos->second, what + " POSITION", TINYGLTF_TYPE_VEC3);
    if (d.positions.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
      fail(what + ": POSITION must be float");
    std::uint64_t n = d.positions.count;
    if (p.indices >= 0) {
      d.indexed = true;
      d.indices = accessor(p.indices, what + " indices", TINYGLTF_TYPE_SCALAR);
      if (d.indices.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT)
        fail(what + ": indices must be unsigned integers");
      n = d.indices.count;
    }
    if (n % 3 != 0) fail(what + ": " + std::to_string(n) + " vertices is not a multiple of 3");
    d.triangles = n / 3;
    return d;
  }

  Counts count(const tinygltf::Primitive& p, std::size_t node) const {
    const PrimitiveData d = primitive(p, node);
    if (d.skip) return {};
    return {d.positions.count, d.triangles};
  }

  static std::uint32_t load_index(const AccessorView& a, std::uint64_t i) {
    const unsigned char* p = a.data + i * a.stride;
    switch (a.component_type) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return p[0];
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return static_cast<std::uint32_t>(p[0] | (p[1] << 8));
      default: return le_u32(reinterpret_cast<const char*>(p));
    }
  }

  // A node's object: its name, else its mesh's, else "node N".
  std::string object_name(std::size_t node) const {
    const tinygltf::Node& n = m_.nodes[node];
    std::string name = n.name;
    if (name.empty()) name = m_.meshes[static_cast<std::size_t>(n.mesh)].name;
    if (name.empty()) name = "node " + std::to_string(node);
    return name;
  }

  void emit(const Instance& inst) {
    const tinygltf::Mesh& gm = m_.meshes[static_cast<std::size_t>(m_.nodes[inst.node].mesh)];
    bool named = false;  // the object is numbered at the instance's first triangle primitive
    for (const tinygltf::Primitive& p : gm.primitives) {
      const PrimitiveData d = primitive(p, inst.node);
      if (d.skip) continue;
      if (!named) mesh_.object(object_name(inst.node));
      named = true;
      const auto base = static_cast<std::uint32_t>(mesh_.vertex_count());
      for (std::uint64_t i = 0; i < d.positions.count; ++i) {
        float xyz[3];
        std::memcpy(xyz, d.positions.data + i * d.positions.stride, sizeof xyz);  // little-endian hosts
        const glm::dvec4 w = inst.world * glm::dvec4(xyz[0], xyz[1], xyz[2], 1.0);
        const glm::vec3 v(static_cast<float>(w.x), static_cast<float>(w.y), static_cast<float>(w.z));
        if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
          fail("node " + std::to_string(inst.node) + ": position " + std::to_string(i) +
               " is not finite (after its node transform)");
        mesh_.vertex(v);
      }
      for (std::uint64_t t = 0; t < d.triangles; ++t) {
        std::uint32_t c[3];
        for (int k = 0; k < 3; ++k) {
          const std::uint64_t j = 3 * t + static_cast<std::uint64_t>(k);
          c[k] = d.indexed ? load_index(d.indices, j) : static_cast<std::uint32_t>(j);
          if (c[k] >= d.positions.count)
            fail("node " + std::to_string(inst.node) + ": index " + std::to_string(c[k]) +
                 " is out of range (" + std::to_string(d.positions.count) + " positions)");
        }
        mesh_.triangle(base + c[0], base + c[1], base + c[2]);
      }
    }
  }

  const tinygltf::Model& m_;
  const std::string& name_;
  std::vector<Instance> instances_;
  MeshBuilder mesh_;
};

}  // namespace

Mesh parse_gltf(std::string_view bytes, const std::string& name, bool binary,
                const std::string& base_dir) {
  if (bytes.size() > UINT32_MAX) throw InputError(name + ": larger than 4 GiB");
  std::string_view json = bytes;
  if (binary && bytes.size() >= 20) {
    const std::uint64_t len = le_u32(bytes.data() + 12);
    json = 20 + len <= bytes.size() ? bytes.substr(20, len) : std::string_view();
  }
  if (json_nesting(json) > kMaxGltfNesting)
    throw InputError(name + ": JSON nested deeper than " + std::to_string(kMaxGltfNesting) + " levels");

  FsContext ctx{!base_dir.empty()};
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks({fs_file_exists, fs_expand, fs_read, fs_write, &ctx});
  loader.SetImageLoader(ignore_image, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const auto size = static_cast<unsigned int>(bytes.size());
  bool ok = false;
  try {
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                              reinterpret_cast<const unsigned char*>(bytes.data()),
                                              size, base_dir)
                : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), size, base_dir);
  } catch (const std::exception& e) {
    throw InputError(name + ": invalid glTF (" + one_line(e.what()) + ")");
  }
  if (!ok) throw InputError(name + ": invalid glTF: " + one_line(err.empty() ? "unknown error" : err));
  return SceneReader(model, name).run();
}

Mesh load_gltf(const std::string& path) {
  const std::string bytes = read_mesh_file(path);
  const bool binary = bytes.size() >= 4 && bytes.compare(0, 4, "glTF") == 0;
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  return parse_gltf(bytes, path, binary, dir);
}

}  // namespace vkpick
