#include "scene/gltf_camera.h"

#include <cmath>
#include <numbers>

#include "base/errors.h"

namespace vkpick {

namespace {

class NodeCameraMotion final : public CameraMotion {
 public:
  NodeCameraMotion(std::shared_ptr<const AnimatedScene> scene, std::size_t visit,
                   nlohmann::json description)
      : scene_(std::move(scene)), visit_(visit), description_(std::move(description)) {}

  CameraPose pose_at(double tau) const override {
    const glm::dmat4 w = world_matrices(scene_->graph(), scene_->pose(tau))[visit_];
    const glm::dvec3 eye(w[3]);
    const glm::dvec3 forward = -glm::dvec3(w[2]);  // W (0, 0, -1, 0)
    return {eye, eye + forward, glm::dvec3(w[1])};
  }

  nlohmann::json describe() const override { return description_; }

 private:
  std::shared_ptr<const AnimatedScene> scene_;
  std::size_t visit_;
  nlohmann::json description_;
};

nlohmann::json vec_json(const glm::dvec3& v) {
  return {v.x, v.y, v.z};
}

}  // namespace

bool is_gltf_camera_spec(const std::string& spec) {
  return spec == kGltfCameraSpec || spec.rfind(std::string(kGltfCameraSpec) + ":", 0) == 0;
}

CameraSpec gltf_camera(const std::shared_ptr<const SceneGraph>& graph,
                       const std::shared_ptr<const AnimatedScene>& motion, const std::string& spec,
                       std::uint32_t width, std::uint32_t height, const glm::dvec3& origin) {
  const std::string want =
      spec.size() > kGltfCameraSpec.size() ? spec.substr(kGltfCameraSpec.size() + 1) : "";
  const std::string label = "--camera " + printable(spec);
  if (!graph) throw InputError(label + ": the mesh is not a glTF file (or builtin:orbit)");
  // The camera nodes of the scene, in traversal order.
  std::optional<std::size_t> chosen;
  std::string names;
  for (int pass = 0; pass < 2 && !chosen; ++pass) {
    for (std::size_t vi = 0; vi < graph->visits.size(); ++vi) {
      const SceneNode& n = graph->nodes[graph->visits[vi].node];
      if (n.camera < 0) continue;
      const SceneCamera& c = graph->cameras[static_cast<std::size_t>(n.camera)];
      if (pass == 0)
        names += (names.empty() ? "" : ", ") + ("'" + printable(n.name) + "'") +
                 (c.name.empty() ? "" : " (camera '" + printable(c.name) + "')");
      // Node names first, then camera names.
      if (want.empty() || (pass == 0 ? n.name == want : c.name == want)) {
        chosen = vi;
        break;
      }
    }
  }
  if (!chosen) {
    if (names.empty())
      throw InputError(graph->source + ": " + label + ": the file has no camera in its scene");
    throw InputError(graph->source + ": " + label + ": no camera node or camera named '" +
                     printable(want) + "' (the scene's camera nodes: " + names + ")");
  }
  const std::size_t node = graph->visits[*chosen].node;
  const SceneNode& n = graph->nodes[node];
  const SceneCamera& c = graph->cameras[static_cast<std::size_t>(n.camera)];
  const std::string what = graph->source + ": camera " + std::to_string(n.camera) +
                           (c.name.empty() ? "" : " '" + printable(c.name) + "'") + " (node " +
                           std::to_string(node) + ")";
  if (c.type != "perspective")
    throw InputError(what + " is " + printable(c.type) +
                     "; only perspective cameras are supported");
  if (!c.zfar)
    throw InputError(what +
                     " has no zfar (an infinite far plane); vkpick needs a finite far: "
                     "give a camera file instead");
  const auto scene =
      motion ? motion : std::make_shared<const AnimatedScene>(graph, std::vector<std::size_t>{});
  auto cam_motion = std::make_shared<NodeCameraMotion>(scene, *chosen,
                                                       nlohmann::json{{"node", node},
                                                                      {"node_name", n.name},
                                                                      {"camera", n.camera},
                                                                      {"name", c.name},
                                                                      {"yfov", c.yfov},
                                                                      {"znear", c.znear},
                                                                      {"zfar", *c.zfar}});
  // The camera file of its pose at time 0 gives the projection and the checks.
  const CameraPose p0 = cam_motion->pose_at(0.0);
  const nlohmann::json j = {
      {"eye", vec_json(p0.eye)}, {"at", vec_json(p0.at)},
      {"up", vec_json(p0.up)},   {"width", width},
      {"height", height},        {"fovy_deg", c.yfov * (180.0 / std::numbers::pi)},
      {"near", c.znear},         {"far", *c.zfar}};
  CameraSpec spec_out = parse_camera(j, what, origin);
  spec_out.motion = std::move(cam_motion);
  spec_out.duration = scene->duration();
  spec_out.source = camera_to_json(spec_out);
  return spec_out;
}

}  // namespace vkpick
