#include "scene/scene_graph.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include "base/errors.h"

namespace vkpick {

glm::dmat4 trs_matrix(const glm::dvec3& t, const glm::dvec4& r, const glm::dvec3& s) {
  const glm::dmat4 tm = glm::translate(glm::dmat4(1.0), t);
  const glm::dmat4 rm = glm::mat4_cast(glm::dquat(r.w, r.x, r.y, r.z));
  const glm::dmat4 sm = glm::scale(glm::dmat4(1.0), s);
  return tm * rm * sm;
}

namespace {

glm::dmat4 rest_matrix(const NodeTransform& n) {
  return n.has_matrix ? n.matrix : trs_matrix(n.translation, n.rotation, n.scale);
}

// A node's object: its name, else its mesh's, else "node N".
std::string object_name(const SceneGraph& g, std::size_t node) {
  const SceneNode& n = g.nodes[node];
  std::string name = n.name;
  if (name.empty()) name = g.meshes[static_cast<std::size_t>(n.mesh)].name;
  if (name.empty()) name = "node " + std::to_string(node);
  return name;
}

}  // namespace

Pose rest_pose(const SceneGraph& graph) {
  Pose pose;
  pose.reserve(graph.nodes.size());
  for (const SceneNode& n : graph.nodes) pose.push_back(rest_matrix(n.rest));
  return pose;
}

Pose pose_at(const SceneGraph& graph, const Animation& animation, double tau) {
  // The rest values of the animated nodes, overridden path by path.
  std::vector<NodeTransform> trs(graph.nodes.size());
  std::vector<bool> animated(graph.nodes.size(), false);
  for (const AnimationChannel& c : animation.channels) {
    if (!animated[c.node]) trs[c.node] = graph.nodes[c.node].rest;
    animated[c.node] = true;
    const glm::dvec4 v = sample(animation.samplers[c.sampler], c.path, tau);
    switch (c.path) {
      case AnimatedPath::translation: trs[c.node].translation = glm::dvec3(v); break;
      case AnimatedPath::rotation: trs[c.node].rotation = v; break;
      case AnimatedPath::scale: trs[c.node].scale = glm::dvec3(v); break;
    }
  }
  Pose pose = rest_pose(graph);
  for (std::size_t i = 0; i < pose.size(); ++i)
    if (animated[i]) pose[i] = trs_matrix(trs[i].translation, trs[i].rotation, trs[i].scale);
  return pose;
}

std::vector<glm::dmat4> world_matrices(const SceneGraph& graph, const Pose& pose) {
  std::vector<glm::dmat4> world;
  world.reserve(graph.visits.size());
  for (const SceneVisit& v : graph.visits) {
    const glm::dmat4 parent =
        v.parent < 0 ? glm::dmat4(1.0) : world[static_cast<std::size_t>(v.parent)];
    world.push_back(parent * pose[v.node]);
  }
  return world;
}

Mesh flatten(const SceneGraph& graph, const Pose& pose, const OriginChoice& origin) {
  const std::vector<glm::dmat4> world = world_matrices(graph, pose);
  MeshBuilder mesh(graph.source);
  mesh.reserve(graph.vertex_total, graph.triangle_total);
  for (std::size_t vi = 0; vi < graph.visits.size(); ++vi) {
    const std::size_t node = graph.visits[vi].node;
    const int mesh_index = graph.nodes[node].mesh;
    if (mesh_index < 0) continue;
    const LocalMesh& local = graph.meshes[static_cast<std::size_t>(mesh_index)];
    if (!local.has_triangles) continue;
    // The object is numbered at the node's first triangle primitive.
    mesh.object(object_name(graph, node));
    const auto base = static_cast<std::uint32_t>(mesh.vertex_count());
    const glm::dmat4& w = world[vi];
    for (std::size_t i = 0; i < local.positions.size(); ++i) {
      const glm::vec3& p = local.positions[i];
      const glm::dvec4 q = w * glm::dvec4(p.x, p.y, p.z, 1.0);
      const glm::vec3 v(static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z));
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
        // Named as the primitive numbers it.
        const auto prim =
            std::upper_bound(local.primitive_first.begin(), local.primitive_first.end(), i) - 1;
        throw InputError(graph.source + ": node " + std::to_string(node) + ": position " +
                         std::to_string(i - *prim) + " is not finite (after its node transform)");
      }
      mesh.vertex_exact(glm::dvec3(q), v);
    }
    for (const glm::uvec3& t : local.triangles) mesh.triangle(base + t.x, base + t.y, base + t.z);
  }
  Mesh out = std::move(mesh).finish();
  place_mesh(out, origin);
  return out;
}

std::vector<std::size_t> moving_visits(const SceneGraph& graph, const Animation& animation) {
  std::vector<bool> targeted(graph.nodes.size(), false);
  for (const AnimationChannel& c : animation.channels) targeted[c.node] = true;
  std::vector<bool> moving(graph.visits.size(), false);
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < graph.visits.size(); ++i) {
    const SceneVisit& v = graph.visits[i];
    // Pre-order: a parent's visit comes before its children's.
    moving[i] = targeted[v.node] || (v.parent >= 0 && moving[static_cast<std::size_t>(v.parent)]);
    if (moving[i]) out.push_back(i);
  }
  return out;
}

namespace {

// "3 'arm'", or "3" without a name.
std::string numbered(std::size_t i, const std::string& name) {
  return std::to_string(i) + (name.empty() ? "" : " '" + printable(name) + "'");
}

}  // namespace

std::optional<std::string> animation_conflict(const SceneGraph& graph) {
  // The first animation targeting each (node, path).
  std::map<std::pair<std::size_t, AnimatedPath>, std::size_t> first;
  for (std::size_t ai = 0; ai < graph.animations.size(); ++ai) {
    for (const AnimationChannel& c : graph.animations[ai].channels) {
      const auto [it, added] = first.try_emplace({c.node, c.path}, ai);
      if (added || it->second == ai) continue;
      const std::size_t a = it->second;
      return "animations " + numbered(a, graph.animations[a].name) + " and " +
             numbered(ai, graph.animations[ai].name) + " both target the " + name_of(c.path) +
             " of node " + numbered(c.node, graph.nodes[c.node].name);
    }
  }
  return std::nullopt;
}

AnimationChoice choose_animation(const SceneGraph& graph, const std::string& choice) {
  const std::size_t n = graph.animations.size();
  if (choice == "none") return {};
  if (choice.empty() || choice == "all") {
    AnimationChoice all;
    for (std::size_t i = 0; i < n; ++i) all.indices.push_back(i);
    if (n < 2) return all;
    const std::optional<std::string> conflict = animation_conflict(graph);
    if (!conflict) return all;
    if (choice == "all")
      throw InputError(graph.source + ": --animation all: " + *conflict +
                       ", so they cannot play together; choose one with --animation INDEX|NAME");
    return {{0},
            graph.source + ": plays animation " + numbered(0, graph.animations[0].name) + " of " +
                std::to_string(n) + ", not all: " + *conflict +
                " (choose with --animation INDEX|NAME)"};
  }
  auto listing = [&] {
    if (n == 0) return std::string(" (it has no animations)");
    std::string s = " (it has " + std::to_string(n) + ": ";
    for (std::size_t i = 0; i < n; ++i)
      s += (i ? ", " : "") + std::to_string(i) + " '" + printable(graph.animations[i].name) + "'";
    return s + "; or all, or none)";
  };
  const bool digits = choice.size() <= 9 && std::all_of(choice.begin(), choice.end(), [](char c) {
                        return c >= '0' && c <= '9';
                      });
  if (digits) {
    const std::size_t i = std::stoul(choice);
    if (i >= n)
      throw InputError(graph.source + ": --animation " + choice + " does not exist" + listing());
    return {{i}, ""};
  }
  for (std::size_t i = 0; i < n; ++i)
    if (graph.animations[i].name == choice) return {{i}, ""};
  throw InputError(graph.source + ": no animation named '" + printable(choice) + "'" + listing());
}

Animation merge_animations(const SceneGraph& graph, const std::vector<std::size_t>& indices) {
  Animation out;
  for (std::size_t ai : indices) {
    const Animation& a = graph.animations[ai];
    const std::size_t base = out.samplers.size();
    out.samplers.insert(out.samplers.end(), a.samplers.begin(), a.samplers.end());
    for (AnimationChannel c : a.channels) {
      c.sampler += base;
      out.channels.push_back(c);
    }
    out.duration = std::max(out.duration, a.duration);
  }
  return out;
}

AnimatedScene::AnimatedScene(std::shared_ptr<const SceneGraph> graph,
                             std::vector<std::size_t> animations, const glm::dvec3& origin)
    : graph_(std::move(graph)), animations_(std::move(animations)), origin_(origin) {
  if (animations_.size() > 1) merged_ = merge_animations(*graph_, animations_);
  if (const Animation* a = this->animation()) moving_ = moving_visits(*graph_, *a);
  for (std::size_t vi : moving_) {
    const int mesh = graph_->nodes[graph_->visits[vi].node].mesh;
    if (mesh >= 0 && graph_->meshes[static_cast<std::size_t>(mesh)].has_triangles) moves_ = true;
  }
}

const Animation* AnimatedScene::animation() const {
  if (merged_) return &*merged_;
  return animations_.empty() ? nullptr : &graph_->animations[animations_.front()];
}

nlohmann::json AnimatedScene::animation_id() const {
  if (animations_.empty()) return nullptr;
  if (animations_.size() > 1) return "all";
  return animations_.front();
}

double AnimatedScene::duration() const {
  const Animation* a = animation();
  return a ? a->duration : 0.0;
}

Pose AnimatedScene::pose(double tau) const {
  const Animation* a = animation();
  return a ? pose_at(*graph_, *a, tau) : rest_pose(*graph_);
}

Mesh AnimatedScene::mesh_at(double tau) const {
  return flatten(*graph_, pose(tau), {OriginChoice::Kind::given, origin_});
}

std::vector<glm::dmat4> AnimatedScene::world_at(double tau) const {
  return world_matrices(*graph_, pose(tau));
}

std::vector<AnimatedScene::NodeMatrix> AnimatedScene::moving_matrices(double tau) const {
  std::vector<NodeMatrix> out;
  if (moving_.empty()) return out;
  const std::vector<glm::dmat4> world = world_matrices(*graph_, pose(tau));
  for (std::size_t vi : moving_) {
    const std::size_t node = graph_->visits[vi].node;
    out.push_back({node, graph_->nodes[node].name, world[vi]});
  }
  return out;
}

}  // namespace vkpick
