#include "requests/mesh_info.h"

#include <limits>
#include <sstream>
#include <vector>

#include "base/errors.h"
#include "base/json_text.h"

namespace vkpick {

namespace {

struct MeshSummary {
  Bounds bounds;
  std::size_t zero_area = 0;
  std::vector<std::size_t> object_triangles;
};

MeshSummary summarize(const Mesh& mesh) {
  MeshSummary s;
  s.object_triangles.assign(mesh.object_names.size(), 0);
  const std::vector<gpu::Triangle> tris = to_gpu_triangles(mesh);  // decides zero area once
  s.bounds = mesh_bounds(mesh);
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (tris[i].v0.w == 0.0f) ++s.zero_area;
    ++s.object_triangles[mesh.triangle_object[i]];
  }
  return s;
}

// The bounds as world coordinates: the floats with origin (0, 0, 0), else origin + them
// in double.
nlohmann::json bound_json(const Mesh& mesh, const glm::vec3& p) {
  if (mesh.origin == glm::dvec3(0.0)) return {p.x, p.y, p.z};
  const glm::dvec3 w = world_position(mesh, p);
  return {w.x, w.y, w.z};
}

}  // namespace

InfoCamera info_camera(const Mesh& mesh, const std::optional<CameraSpec>& builtin) {
  if (builtin) return {camera_to_json(*builtin), ""};
  try {
    return {camera_to_json(default_camera(mesh)), ""};
  } catch (const InputError& e) {
    return {nullptr, e.what()};
  }
}

nlohmann::json mesh_info_json(const Mesh& mesh, const InfoCamera& camera) {
  const MeshSummary s = summarize(mesh);
  const glm::vec3 lo = s.bounds.lo, hi = s.bounds.hi;
  nlohmann::json objects = nlohmann::json::array();
  for (std::size_t i = 0; i < mesh.object_names.size(); ++i)
    objects.push_back(
        {{"id", i}, {"name", mesh.object_names[i]}, {"triangles", s.object_triangles[i]}});
  nlohmann::json j = {
      {"mesh", mesh.source},
      {"triangles", mesh.triangles.size()},
      {"vertices", mesh.vertices.size()},
      {"objects", objects},
      {"bounds", {{"min", bound_json(mesh, lo)}, {"max", bound_json(mesh, hi)}}},
      {"zero_area_triangles", s.zero_area},
      {"hash", mesh_hash(mesh)},
      {"default_camera", camera.camera},
  };
  if (mesh.origin != glm::dvec3(0.0)) j["origin"] = {mesh.origin.x, mesh.origin.y, mesh.origin.z};
  return j;
}

std::string mesh_info_text(const Mesh& mesh, const InfoCamera& camera) {
  const MeshSummary s = summarize(mesh);
  const glm::vec3 lo = s.bounds.lo, hi = s.bounds.hi;
  std::ostringstream out;
  out << "mesh: " << mesh.source << "\n"
      << "triangles: " << mesh.triangles.size() << "\n"
      << "vertices: " << mesh.vertices.size() << "\n"
      << "zero-area triangles: " << s.zero_area << "\n"
      << "bounds: ";
  if (mesh.origin == glm::dvec3(0.0)) {
    out << "(" << lo.x << ", " << lo.y << ", " << lo.z << ") .. (" << hi.x << ", " << hi.y << ", "
        << hi.z << ")\n";
  } else {
    out << point_text(mesh.origin, lo) << " .. " << point_text(mesh.origin, hi) << "\n"
        << "origin: " << point_text(mesh.origin, glm::vec3(0.0f)) << "\n";
  }
  out << "hash: " << mesh_hash(mesh) << "\n"
      << "default camera: "
      << (camera.camera.is_null() ? "none (" + camera.none_reason + ")" : camera.camera.dump())
      << "\n"
      << "objects: " << mesh.object_names.size() << "\n";
  for (std::size_t i = 0; i < mesh.object_names.size(); ++i)
    out << "  " << i << " " << mesh.object_names[i] << ": " << s.object_triangles[i]
        << " triangles\n";
  return out.str();
}

}  // namespace vkpick
