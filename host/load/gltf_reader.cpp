#include "load/gltf_scene.h"
#include "load/mesh_readers.h"

#include <algorithm>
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

#include "base/errors.h"
#include "base/json_text.h"
#include "base/names.h"
#include "io/json_input.h"
#include "load/mesh_io.h"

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

std::string fs_expand(const std::string& path, void*) {
  return path;
}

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

int components_of(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    default: return 0;
  }
}

// Reads the file's scene into a SceneGraph (scene/scene_graph.h): the traversal, the meshes
// its nodes use (in local space), cameras and animations, everything checked.
class SceneReader {
 public:
  SceneReader(const tinygltf::Model& model, const std::string& name) : m_(model), name_(name) {}

  SceneGraph run() {
    // A required extension changes what the data means (Draco compression, quantized
    // positions...); reading the file without it would give wrong triangles.
    for (const std::string& ext : m_.extensionsRequired)
      fail("requires the glTF extension " + printable(ext) + ", which vkpick does not support");
    g_.source = name_;
    read_nodes();
    collect_visits();
    // Instancing lets a small file name a huge scene: count before allocating.
    std::uint64_t vertices = 0, triangles = 0;
    for (const SceneVisit& v : g_.visits) {
      const int mesh = g_.nodes[v.node].mesh;
      if (mesh < 0) continue;
      for (const tinygltf::Primitive& prim : m_.meshes[static_cast<std::size_t>(mesh)].primitives) {
        Counts c = count(prim, v.node);
        vertices = sat_add(vertices, c.vertices);
        triangles = sat_add(triangles, c.triangles);
      }
    }
    check_host_memory(name_, vertices, triangles);
    if (vertices > UINT32_MAX) fail(std::to_string(vertices) + " vertices; at most 2^32 - 1 fit");
    g_.vertex_total = vertices;
    g_.triangle_total = triangles;
    g_.meshes.resize(m_.meshes.size());
    for (std::size_t i = 0; i < m_.meshes.size(); ++i) g_.meshes[i].name = m_.meshes[i].name;
    for (const SceneVisit& v : g_.visits)
      if (g_.nodes[v.node].mesh >= 0) read_mesh(v.node);
    read_cameras();
    read_animations();
    return std::move(g_);
  }

 private:
  struct Counts {
    std::uint64_t vertices = 0, triangles = 0;
  };

  [[noreturn]] void fail(const std::string& msg) const { throw InputError(name_ + ": " + msg); }

  NodeTransform rest_transform(const tinygltf::Node& n, std::size_t index) const {
    const std::string what = "node " + std::to_string(index);
    NodeTransform t;
    if (!n.matrix.empty()) {
      if (n.matrix.size() != 16) fail(what + ": matrix needs 16 numbers");
      if (!n.translation.empty() || !n.rotation.empty() || !n.scale.empty())
        fail(what + ": has both matrix and translation/rotation/scale");
      t.has_matrix = true;
      t.matrix = glm::make_mat4(n.matrix.data());  // glTF and GLM are column-major
      return t;
    }
    if (!n.translation.empty()) {
      if (n.translation.size() != 3) fail(what + ": translation needs 3 numbers");
      t.translation = glm::dvec3(n.translation[0], n.translation[1], n.translation[2]);
    }
    if (!n.rotation.empty()) {
      if (n.rotation.size() != 4) fail(what + ": rotation needs 4 numbers (x, y, z, w)");
      t.rotation = glm::dvec4(n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]);
    }
    if (!n.scale.empty()) {
      if (n.scale.size() != 3) fail(what + ": scale needs 3 numbers");
      t.scale = glm::dvec3(n.scale[0], n.scale[1], n.scale[2]);
    }
    return t;
  }

  // Every node's name, mesh, camera and rest transform (the indices are checked where
  // the scene reaches the node).
  void read_nodes() {
    g_.nodes.resize(m_.nodes.size());
    for (std::size_t i = 0; i < m_.nodes.size(); ++i) {
      g_.nodes[i].name = m_.nodes[i].name;
      g_.nodes[i].mesh = m_.nodes[i].mesh;
      g_.nodes[i].camera = m_.nodes[i].camera;
    }
  }

  // Depth-first pre-order with an explicit stack (a long chain of nodes must not
  // exhaust the call stack); each node at most once.
  void collect_visits() {
    std::vector<int> roots;
    if (!m_.scenes.empty()) {
      const int s = m_.defaultScene >= 0 ? m_.defaultScene : 0;
      if (static_cast<std::size_t>(s) >= m_.scenes.size())
        fail("scene " + std::to_string(s) + " does not exist (" + std::to_string(m_.scenes.size()) +
             " scenes)");
      roots = m_.scenes[static_cast<std::size_t>(s)].nodes;
    } else {
      std::vector<bool> is_child(m_.nodes.size(), false);
      for (const tinygltf::Node& n : m_.nodes)
        for (int c : n.children)
          if (c >= 0 && static_cast<std::size_t>(c) < m_.nodes.size())
            is_child[static_cast<std::size_t>(c)] = true;
      for (std::size_t i = 0; i < m_.nodes.size(); ++i)
        if (!is_child[i]) roots.push_back(static_cast<int>(i));
    }
    std::vector<bool> seen(m_.nodes.size(), false);
    std::vector<std::pair<int, std::ptrdiff_t>> stack;  // node, parent visit
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, -1);
    while (!stack.empty()) {
      auto [index, parent] = stack.back();
      stack.pop_back();
      if (index < 0 || static_cast<std::size_t>(index) >= m_.nodes.size())
        fail("node index " + std::to_string(index) + " is out of range (" +
             std::to_string(m_.nodes.size()) + " nodes)");
      const auto i = static_cast<std::size_t>(index);
      if (seen[i])
        fail("node " + std::to_string(i) + " is reached twice (a cycle, or two parents)");
      seen[i] = true;
      const tinygltf::Node& n = m_.nodes[i];
      g_.nodes[i].rest = rest_transform(n, i);
      if (n.skin >= 0)
        fail("node " + std::to_string(i) + describe_name(n.name) + " is skinned (skin " +
             std::to_string(n.skin) + "); skins are not supported");
      if (n.mesh >= 0) {
        if (static_cast<std::size_t>(n.mesh) >= m_.meshes.size())
          fail("node " + std::to_string(i) + " uses mesh " + std::to_string(n.mesh) + " of " +
               std::to_string(m_.meshes.size()));
      } else if (n.mesh < -1) {
        fail("node " + std::to_string(i) + " has mesh index " + std::to_string(n.mesh));
      }
      if (n.camera >= 0 && static_cast<std::size_t>(n.camera) >= m_.cameras.size())
        fail("node " + std::to_string(i) + " uses camera " + std::to_string(n.camera) + " of " +
             std::to_string(m_.cameras.size()));
      const auto visit = static_cast<std::ptrdiff_t>(g_.visits.size());
      g_.visits.push_back({i, parent});
      for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.emplace_back(*c, visit);
    }
  }

  static std::string describe_name(const std::string& name) {
    return name.empty() ? std::string() : " '" + printable(name) + "'";
  }

  AccessorView accessor(int index, const std::string& what, int want_type) const {
    if (index < 0 || static_cast<std::size_t>(index) >= m_.accessors.size())
      fail(what + ": accessor " + std::to_string(index) + " of " +
           std::to_string(m_.accessors.size()));
    const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(index)];
    const std::string where = what + " (accessor " + std::to_string(index) + ")";
    if (a.sparse.isSparse) fail(where + ": sparse accessors are not supported");
    if (a.type != want_type) fail(where + ": wrong accessor type");
    if (a.bufferView < 0 || static_cast<std::size_t>(a.bufferView) >= m_.bufferViews.size())
      fail(where + ": bufferView " + std::to_string(a.bufferView) + " of " +
           std::to_string(m_.bufferViews.size()));
    const tinygltf::BufferView& v = m_.bufferViews[static_cast<std::size_t>(a.bufferView)];
    if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= m_.buffers.size())
      fail(where + ": buffer " + std::to_string(v.buffer) + " of " +
           std::to_string(m_.buffers.size()));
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
    const std::uint64_t elem = component * static_cast<std::uint64_t>(components_of(want_type));
    const std::uint64_t stride = v.byteStride ? v.byteStride : elem;
    if (stride < elem) fail(where + ": byteStride is smaller than an element");
    const std::uint64_t off = a.byteOffset, count = a.count;
    if (count > 0) {
      // off + (count - 1) * stride + elem <= view_len, without overflow.
      if (off > view_len || elem > view_len - off || (count - 1) > (view_len - off - elem) / stride)
        fail(where + ": " + std::to_string(count) +
             " elements reach past the end of its buffer view");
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
    // Morph targets move positions by weights vkpick does not evaluate.
    if (!p.targets.empty())
      fail(what + " of mesh " + std::to_string(m_.nodes[node].mesh) +
           " has morph targets; morph targets are not supported");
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
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
        return static_cast<std::uint32_t>(p[0] | (p[1] << 8));
      default: return le_u32(reinterpret_cast<const char*>(p));
    }
  }

  static float load_float(const unsigned char* p) {
    float f;
    std::memcpy(&f, p, sizeof f);  // little-endian hosts
    return f;
  }

  // The mesh of `node` in its own space, read once (messages name the first node using it).
  void read_mesh(std::size_t node) {
    LocalMesh& mesh = g_.meshes[static_cast<std::size_t>(g_.nodes[node].mesh)];
    if (mesh.read) return;
    mesh.read = true;
    const tinygltf::Mesh& gm = m_.meshes[static_cast<std::size_t>(g_.nodes[node].mesh)];
    for (const tinygltf::Primitive& p : gm.primitives) {
      const PrimitiveData d = primitive(p, node);
      if (d.skip) continue;
      mesh.has_triangles = true;
      const auto base = static_cast<std::uint32_t>(mesh.positions.size());
      mesh.primitive_first.push_back(base);
      for (std::uint64_t i = 0; i < d.positions.count; ++i) {
        const unsigned char* v = d.positions.data + i * d.positions.stride;
        mesh.positions.emplace_back(load_float(v), load_float(v + 4), load_float(v + 8));
      }
      for (std::uint64_t t = 0; t < d.triangles; ++t) {
        std::uint32_t c[3];
        for (int k = 0; k < 3; ++k) {
          const std::uint64_t j = 3 * t + static_cast<std::uint64_t>(k);
          c[k] = d.indexed ? load_index(d.indices, j) : static_cast<std::uint32_t>(j);
          if (c[k] >= d.positions.count)
            fail("node " + std::to_string(node) + ": index " + std::to_string(c[k]) +
                 " is out of range (" + std::to_string(d.positions.count) + " positions)");
        }
        mesh.triangles.emplace_back(base + c[0], base + c[1], base + c[2]);
      }
    }
  }

  void read_cameras() {
    for (std::size_t i = 0; i < m_.cameras.size(); ++i) {
      const tinygltf::Camera& c = m_.cameras[i];
      SceneCamera cam;
      cam.name = c.name;
      cam.type = c.type;
      if (c.type == "perspective") {
        cam.yfov = c.perspective.yfov;
        cam.znear = c.perspective.znear;
        if (c.perspective.zfar > 0) cam.zfar = c.perspective.zfar;  // tinygltf: 0 = absent
      }
      g_.cameras.push_back(cam);
    }
  }

  // A sampler's key times and values, checked (the glTF 2.0 specification, 3.11).
  AnimationSampler read_sampler(const tinygltf::AnimationSampler& s, AnimatedPath path,
                                const std::string& what) const {
    AnimationSampler out;
    const std::optional<Interpolation> interpolation =
        value_in(kInterpolationNames, s.interpolation);
    if (!interpolation)
      fail(what + ": interpolation '" + printable(s.interpolation) +
           "' is not one of LINEAR, STEP, CUBICSPLINE");
    out.interpolation = *interpolation;
    const AccessorView in = accessor(s.input, what + " input", TINYGLTF_TYPE_SCALAR);
    if (in.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
      fail(what + " input: key times must be float");
    if (in.count == 0) fail(what + " input: no key times");
    for (std::uint64_t k = 0; k < in.count; ++k) {
      const double t = load_float(in.data + k * in.stride);
      if (!std::isfinite(t))
        fail(what + " input: key " + std::to_string(k) + " time is not finite");
      if (k > 0 && !(t > out.times.back()))
        fail(what + " input: key " + std::to_string(k) + " time " + shortest_text(t) +
             " is not after key " + std::to_string(k - 1) + " time " +
             shortest_text(out.times.back()) + " (key times must increase strictly)");
      out.times.push_back(t);
    }
    const bool rotation = path == AnimatedPath::rotation;
    const int type = rotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3;
    const std::string out_what = what + " output";
    if (s.output >= 0 && static_cast<std::size_t>(s.output) < m_.accessors.size() &&
        m_.accessors[static_cast<std::size_t>(s.output)].type != type)
      fail(out_what + " (accessor " + std::to_string(s.output) + "): " + name_of(path) + " needs " +
           (rotation ? "VEC4" : "VEC3") + " values");
    const AccessorView outv = accessor(s.output, out_what, type);
    if (outv.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
      fail(out_what + ": " + name_of(path) + " values must be float" +
           (rotation ? " (normalized integer rotations are not supported)" : ""));
    const std::uint64_t per_key = out.interpolation == Interpolation::cubic_spline ? 3 : 1;
    if (outv.count != in.count * per_key)
      fail(out_what + ": " + std::to_string(outv.count) + " values for " +
           std::to_string(in.count) + " key times; " + name_of(out.interpolation) + " needs " +
           std::to_string(in.count * per_key) +
           (per_key == 3 ? " (in-tangent, value, out-tangent per key)" : ""));
    for (std::uint64_t k = 0; k < outv.count; ++k) {
      const unsigned char* p = outv.data + k * outv.stride;
      glm::dvec4 v(load_float(p), load_float(p + 4), load_float(p + 8),
                   rotation ? load_float(p + 12) : 0.0f);
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z) || !std::isfinite(v.w))
        fail(out_what + ": value " + std::to_string(k) + " is not finite");
      out.values.push_back(v);
    }
    return out;
  }

  void read_animations() {
    for (std::size_t ai = 0; ai < m_.animations.size(); ++ai) {
      const tinygltf::Animation& a = m_.animations[ai];
      const std::string what_a = "animation " + std::to_string(ai) + describe_name(a.name);
      Animation anim;
      anim.name = a.name;
      // Samplers are read for the path the first channel using them targets.
      std::vector<int> sampler_of(a.samplers.size(), -1);
      for (std::size_t ci = 0; ci < a.channels.size(); ++ci) {
        const tinygltf::AnimationChannel& c = a.channels[ci];
        const std::string what = what_a + " channel " + std::to_string(ci);
        if (c.target_node < 0) continue;  // no target: the specification says to ignore it
        if (static_cast<std::size_t>(c.target_node) >= m_.nodes.size())
          fail(what + ": target node " + std::to_string(c.target_node) + " of " +
               std::to_string(m_.nodes.size()));
        const auto node = static_cast<std::size_t>(c.target_node);
        const std::string node_what =
            "node " + std::to_string(node) + describe_name(m_.nodes[node].name);
        const std::optional<AnimatedPath> named = value_in(kAnimatedPathNames, c.target_path);
        if (!named && c.target_path == "weights")
          fail(what + " animates the morph target weights of " + node_what +
               "; weights animations (morph targets) are not supported");
        if (!named)
          fail(what + ": target path '" + printable(c.target_path) +
               "' is not one of translation, rotation, scale");
        const AnimatedPath path = *named;
        if (!m_.nodes[node].matrix.empty())
          fail(what + " animates the " + c.target_path + " of " + node_what +
               ", which has a matrix (an animated node must use translation/rotation/scale)");
        if (c.sampler < 0 || static_cast<std::size_t>(c.sampler) >= a.samplers.size())
          fail(what + ": sampler " + std::to_string(c.sampler) + " of " +
               std::to_string(a.samplers.size()));
        const auto si = static_cast<std::size_t>(c.sampler);
        if (sampler_of[si] < 0) {
          sampler_of[si] = static_cast<int>(anim.samplers.size());
          anim.samplers.push_back(
              read_sampler(a.samplers[si], path, what_a + " sampler " + std::to_string(si)));
        } else {
          // A sampler shared by channels of paths with other value types would be read wrong.
          const std::size_t first = static_cast<std::size_t>(sampler_of[si]);
          const bool rot = path == AnimatedPath::rotation;
          for (const AnimationChannel& earlier : anim.channels)
            if (earlier.sampler == first && (earlier.path == AnimatedPath::rotation) != rot)
              fail(what + ": sampler " + std::to_string(si) + " is shared by a rotation and a " +
                   "translation or scale channel");
        }
        anim.channels.push_back({node, path, static_cast<std::size_t>(sampler_of[si])});
        anim.duration = std::max(
            anim.duration, anim.samplers[static_cast<std::size_t>(sampler_of[si])].times.back());
      }
      g_.animations.push_back(std::move(anim));
    }
  }

  const tinygltf::Model& m_;
  const std::string& name_;
  SceneGraph g_;
};

}  // namespace

SceneGraph parse_gltf_scene(std::string_view bytes, const std::string& name, bool binary,
                            const std::string& base_dir) {
  if (bytes.size() > UINT32_MAX) throw InputError(name + ": larger than 4 GiB");
  std::string_view json = bytes;
  if (binary && bytes.size() >= 20) {
    const std::uint64_t len = le_u32(bytes.data() + 12);
    json = 20 + len <= bytes.size() ? bytes.substr(20, len) : std::string_view();
  }
  if (json_nesting(json) > kMaxGltfNesting)
    throw InputError(name + ": JSON nested deeper than " + std::to_string(kMaxGltfNesting) +
                     " levels");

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
  if (!ok)
    throw InputError(name + ": invalid glTF: " + one_line(err.empty() ? "unknown error" : err));
  return SceneReader(model, name).run();
}

SceneGraph load_gltf_scene(const std::string& path) {
  const std::string bytes = read_mesh_file(path);
  const bool binary = bytes.size() >= 4 && bytes.compare(0, 4, "glTF") == 0;
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  return parse_gltf_scene(bytes, path, binary, dir);
}

Mesh parse_gltf(std::string_view bytes, const std::string& name, bool binary,
                const std::string& base_dir) {
  const SceneGraph graph = parse_gltf_scene(bytes, name, binary, base_dir);
  return flatten(graph, rest_pose(graph));
}

Mesh load_gltf(const std::string& path) {
  const SceneGraph graph = load_gltf_scene(path);
  if (!graph.animations.empty())
    throw InputError(path + ": has " + std::to_string(graph.animations.size()) +
                     " animation(s); it is read animated where a time is given (vkpick pick, "
                     "frames, select, cast --time with --animation), or at rest with "
                     "--animation none");
  return flatten(graph, rest_pose(graph));
}

}  // namespace vkpick
