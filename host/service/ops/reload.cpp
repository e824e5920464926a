// PUT /v1/scene: a new mesh (and camera) from under --scene-root, swapped in by
// Service::reload while the old scene serves on (docs/service.md, "Reload").
#include <algorithm>
#include <filesystem>
#include <iostream>

#include "base/errors.h"
#include "load/open_scene.h"
#include "service/ops/ops.h"
#include "service/service.h"

namespace vkpick::service {

using nlohmann::json;

namespace {

// A path of a reload request: relative, without "..", and inside the root once symlinks
// are resolved. Returns the resolved path.
std::filesystem::path under_scene_root(const std::filesystem::path& root, const std::string& field,
                                       const std::string& rel) {
  namespace fs = std::filesystem;
  const fs::path p(rel);
  if (rel.empty()) throw ServiceError(ErrorCode::bad_path, "\"" + field + "\" is empty");
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory())
    throw ServiceError(ErrorCode::bad_path, "\"" + field + "\": " + rel +
                                                " is absolute; give a path under --scene-root");
  for (const fs::path& part : p)
    if (part == "..")
      throw ServiceError(ErrorCode::bad_path, "\"" + field + "\": " + rel + " has \"..\"");
  std::error_code ec;
  const fs::path full = fs::weakly_canonical(root / p, ec);
  if (ec)
    throw ServiceError(ErrorCode::bad_scene, "\"" + field + "\": " + rel + ": " + ec.message());
  const auto [end, _] = std::mismatch(root.begin(), root.end(), full.begin(), full.end());
  if (end != root.end())
    throw ServiceError(ErrorCode::bad_path,
                       "\"" + field + "\": " + rel + " leaves --scene-root (a symbolic link?)");
  if (!fs::is_regular_file(full, ec))
    throw ServiceError(ErrorCode::bad_scene,
                       "\"" + field + "\": " + rel + " is not a file under --scene-root");
  return full;
}

// The scene the request names, with its camera when it gives one. Throws ServiceError
// (bad_path, bad_scene, bad_request).
SceneSetup open_requested(const ReloadOp& op, const std::string& scene_root,
                          const std::string& animation, std::optional<CameraSpec>& camera) {
  std::error_code ec;
  const std::filesystem::path root = std::filesystem::canonical(scene_root, ec);
  if (ec)
    throw ServiceError(ErrorCode::io_error, "--scene-root " + scene_root + ": " + ec.message());
  const std::string mesh_path = under_scene_root(root, "mesh", op.mesh).string();
  try {
    if (op.camera.is_string()) {
      const std::string cam_path =
          under_scene_root(root, "camera", op.camera.get<std::string>()).string();
      SceneSetup setup = open_scene(mesh_path, cam_path, animation);
      camera = setup.camera;
      return setup;
    }
    SceneSetup setup = open_scene(mesh_path, "", animation);
    if (!op.camera.is_null()) {
      if (!op.camera.is_object())
        throw ServiceError(ErrorCode::bad_request,
                           "\"camera\" must be a camera object or a path under --scene-root");
      camera = parse_camera(op.camera, "the request's \"camera\"");
    }
    return setup;
  } catch (const InputError& e) {
    throw ServiceError(ErrorCode::bad_scene, e.what());
  }
}

}  // namespace

ReloadOp ReloadOp::parse(const json& j) {
  if (!j.is_object())
    throw ServiceError(ErrorCode::bad_request,
                       "the body must be an object {\"mesh\": PATH, \"camera\": ...}");
  for (const auto& [k, v] : j.items())
    if (k != "mesh" && k != "camera" && k != "id" && k != "op")
      throw ServiceError(ErrorCode::bad_request, "unknown field \"" + k + "\" (mesh, camera)");
  if (!j.contains("mesh") || !j.at("mesh").is_string())
    throw ServiceError(ErrorCode::bad_request,
                       "\"mesh\" must be a path (a string) under --scene-root");
  ReloadOp op;
  op.mesh = j.at("mesh").get<std::string>();
  if (j.contains("camera")) op.camera = j.at("camera");
  return op;
}

Response Service::reload_request(std::string_view body) {
  if (options_.scene_root.empty())
    return error(nullptr, ErrorCode::forbidden,
                 "scene reload over HTTP is off: start vkpick serve with --scene-root DIR");
  json j;
  try {
    j = json::parse(body);
  } catch (const json::exception& e) {
    return error(nullptr, ErrorCode::parse_error, std::string("the body is not JSON: ") + e.what());
  }
  json id = j.is_object() && j.contains("id") ? j["id"] : json(nullptr);
  try {
    const ReloadOp op = ReloadOp::parse(j);
    std::optional<CameraSpec> cam;
    SceneSetup setup = open_requested(op, options_.scene_root, options_.animation, cam);
    std::string hash;
    try {
      hash = reload(std::move(setup), std::move(cam));
    } catch (const InputError& e) {
      throw ServiceError(ErrorCode::bad_scene, e.what());
    } catch (const ServiceError&) {
      throw;
    } catch (const std::exception& e) {
      throw ServiceError(ErrorCode::device_error,
                         std::string("the new scene could not be put on the device: ") + e.what());
    }
    const auto s = scene();
    return {json{
        {"id", id},
        {"mesh_hash", hash},
        {"mesh",
         {{"source", s->mesh.source}, {"triangles", s->mesh.triangles.size()}, {"hash", hash}}},
        {"camera", camera_to_json(*camera())}}};
  } catch (const ServiceError& e) {
    ++failed_reloads_;
    std::cerr << "vkpick serve: scene reload failed, the old scene serves on: " << e.what() << "\n";
    return error(id, e.code, e.what());
  }
}

}  // namespace vkpick::service
