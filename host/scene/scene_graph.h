// A scene as glTF describes it: a node hierarchy with local transforms, meshes in their own
// space, cameras and animations, read once (load/gltf_scene.h) and flattened into the
// triangle soup every backend casts against for one pose (a local matrix per node).
//
// Two things stay apart: what the file says (SceneGraph: meshes stored once, in local
// space; the visit order of the scene's nodes) and where things are at a time tau (a
// Pose, and the world matrices it gives). flatten() is the only place a Mesh is made from
// a graph, so a file without animations, or with `--animation none`, gives the same
// triangles bit for bit whichever way it is read (load_mesh or open_scene), and the
// scene at tau is by construction the same file with every local transform replaced by
// its value at tau. A two-level BVH can take the same description: meshes (local space)
// plus instances (SceneGraph::visits with a mesh, and their world matrices).
//
// Numbering (docs/conventions.md, "Mesh formats"): nodes depth first, pre-order; each
// node with a mesh is an object named by the node's name, else its mesh's, else "node N";
// its primitives' triangles in order. Poses change positions, never numbers.
#ifndef VKPICK_HOST_SCENE_SCENE_GRAPH_H
#define VKPICK_HOST_SCENE_SCENE_GRAPH_H

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "scene/animation.h"
#include "scene/mesh.h"

namespace vkpick {

// A node's transform as the file gives it: a matrix, or T * R * S (absent parts are the
// identity: translation 0, rotation (0, 0, 0, 1), scale 1).
struct NodeTransform {
  bool has_matrix = false;
  glm::dmat4 matrix{1.0};  // column-major, as glTF and GLM store it
  glm::dvec3 translation{0.0};
  glm::dvec4 rotation{0.0, 0.0, 0.0, 1.0};  // (x, y, z, w), as glTF writes it
  glm::dvec3 scale{1.0};
};

// T * R * S in double: glm::translate, glm::mat4_cast of the quaternion (not normalized:
// as the file gives it), glm::scale.
glm::dmat4 trs_matrix(const glm::dvec3& t, const glm::dvec4& r, const glm::dvec3& s);

struct SceneNode {
  std::string name;
  int mesh = -1;    // into SceneGraph::meshes, or -1
  int camera = -1;  // into SceneGraph::cameras, or -1
  NodeTransform rest;
};

// A glTF mesh's triangle primitives, in its own space, concatenated in order.
struct LocalMesh {
  std::string name;
  bool read = false;                 // only meshes the scene's nodes use are read
  bool has_triangles = false;        // a primitive of mode TRIANGLES (its node is an object)
  std::vector<glm::vec3> positions;  // every triangle primitive's positions, in order
  std::vector<std::size_t> primitive_first;  // where each primitive's positions start
  std::vector<glm::uvec3> triangles;         // into positions
};

struct SceneCamera {
  std::string name;
  std::string type;  // "perspective" or "orthographic"
  double yfov = 0, znear = 0;
  std::optional<double> zfar;  // absent: infinite
};

// One node as the scene's traversal reaches it.
struct SceneVisit {
  std::size_t node;       // the glTF node index
  std::ptrdiff_t parent;  // the parent's visit index, or -1 for a root
};

struct SceneGraph {
  std::string source;                                  // the file (messages, Mesh::source)
  std::vector<SceneNode> nodes;                        // every node of the file, by index
  std::vector<LocalMesh> meshes;                       // by index
  std::vector<SceneCamera> cameras;                    // by index
  std::vector<Animation> animations;                   // by index
  std::vector<SceneVisit> visits;                      // the scene's nodes, depth first, pre-order
  std::uint64_t vertex_total = 0, triangle_total = 0;  // of the flattened soup
};

// Each node's local matrix, by node index.
using Pose = std::vector<glm::dmat4>;

// The rest pose: each node's matrix, or T * R * S of its rest values.
Pose rest_pose(const SceneGraph& graph);

// The pose at tau: the rest values of every node, with each of the animation's channels'
// translation, rotation or scale replaced by its sample at tau (animation.h).
Pose pose_at(const SceneGraph& graph, const Animation& animation, double tau);

// Each visit's world matrix: parent world * local, from the root (whose parent is the
// identity), in double.
std::vector<glm::dmat4> world_matrices(const SceneGraph& graph, const Pose& pose);

// The triangle soup of the pose: per visit with a mesh, in visit order, its positions
// transformed by the world matrix in double (a result that is not a finite float is an
// InputError naming the node) and placed by place_mesh with `origin` (scene/mesh.h), its
// triangles in order.
Mesh flatten(const SceneGraph& graph, const Pose& pose, const OriginChoice& origin = {});

// The visits whose world matrix depends on time under the animation: the nodes its
// channels target, and their descendants; ascending visit index.
std::vector<std::size_t> moving_visits(const SceneGraph& graph, const Animation& animation);

// What --animation chose: the animations that play together on the one clock (none: the
// rest pose).
struct AnimationChoice {
  std::vector<std::size_t> indices;  // ascending; empty for none
  // Where the default plays only the first animation because two of them target the same
  // node property: one line saying so and why (the front ends print it), else empty.
  std::string note;
};

// The first node property (node and path) that two of the graph's animations both target,
// as "animations 0 'a' and 1 'b' both target the rotation of node 3 'arm'"; nullopt when
// no two do.
std::optional<std::string> animation_conflict(const SceneGraph& graph);

// --animation INDEX|NAME|all|none: "all" every animation together (refused where
// animation_conflict finds a property two of them target); "" (not given) all of them
// where none conflict, else the first with a note; "none" none; digits an index; anything
// else the first animation of that name. A graph without animations plays none for "",
// "all" and "none". Throws InputError naming the file and listing what it has.
AnimationChoice choose_animation(const SceneGraph& graph, const std::string& choice);

// The animations `indices` as one: their samplers and channels in order, the latest
// duration. Each channel is sampled at the one tau and holds its last key after its own end.
Animation merge_animations(const SceneGraph& graph, const std::vector<std::size_t>& indices);

// A graph with its chosen animations playing (or none): the scene at any time.
class AnimatedScene {
 public:
  // `origin`: the scene origin every time's triangles are placed at (one for all times).
  AnimatedScene(std::shared_ptr<const SceneGraph> graph, std::vector<std::size_t> animations,
                const glm::dvec3& origin = glm::dvec3(0.0));

  const SceneGraph& graph() const { return *graph_; }
  // What plays: the chosen animation, or the chosen ones merged (merge_animations); null
  // for none.
  const Animation* animation() const;
  // The chosen animations' indices (ascending; empty for none).
  const std::vector<std::size_t>& animation_indices() const { return animations_; }
  // What plays as info and frames.json name it: the index of the one animation, "all"
  // for several, null for none.
  nlohmann::json animation_id() const;
  // Whether the triangles move: a node with triangles is among the moving ones (an
  // animation that moves only cameras, or nothing, leaves the triangles as at rest).
  bool moves() const { return moves_; }
  double duration() const;  // what plays (the latest of the chosen), 0 for none

  const glm::dvec3& origin() const { return origin_; }
  Pose pose(double tau) const;
  Mesh mesh_at(double tau) const;
  // Each visit's world matrix at tau (world_matrices of pose(tau)).
  std::vector<glm::dmat4> world_at(double tau) const;

  // The moving nodes' world matrices at tau (moving_visits), for frames.json.
  struct NodeMatrix {
    std::size_t node;
    std::string name;
    glm::dmat4 world;
  };
  std::vector<NodeMatrix> moving_matrices(double tau) const;

 private:
  std::shared_ptr<const SceneGraph> graph_;
  std::vector<std::size_t> animations_;
  glm::dvec3 origin_;
  std::optional<Animation> merged_;  // several chosen: merge_animations of them
  std::vector<std::size_t> moving_;
  bool moves_ = false;
};

}  // namespace vkpick

#endif  // VKPICK_HOST_SCENE_SCENE_GRAPH_H
