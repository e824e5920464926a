#include "core/requests.h"

#include <cmath>

#include "core/builtin_scenes.h"

namespace vkpick {

namespace {

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool has_nan(glm::vec3 v) { return std::isnan(v.x) || std::isnan(v.y) || std::isnan(v.z); }

// "<name> (x, y) is outside the WxH viewport".
std::string outside_text(const std::string& name, glm::uvec2 pixel, glm::uvec2 viewport) {
  return name + " (" + std::to_string(pixel.x) + ", " + std::to_string(pixel.y) +
         ") is outside the " + std::to_string(viewport.x) + "x" + std::to_string(viewport.y) +
         " viewport";
}

void check_ray(const gpu::Ray& ray, std::size_t index) {
  // The message is built only on failure: this runs once per ray of large NPY files.
  auto fail = [index](const std::string& why) {
    return InputError("ray " + std::to_string(index) + ": " + why);
  };
  auto check = [&](glm::vec3 v, const char* name) {
    if (has_nan(v)) throw fail(std::string(name) + " has a NaN");
    if (!finite(v)) throw fail(std::string(name) + " is not finite");
  };
  const glm::vec3 direction(ray.direction);
  const float tmin = ray.origin.w, tmax = ray.direction.w;
  check(glm::vec3(ray.origin), "origin");
  check(direction, "direction");
  if (direction == glm::vec3(0.0f)) throw fail("direction is zero");
  if (std::isnan(tmin)) throw fail("tmin is NaN");
  if (std::isnan(tmax)) throw fail("tmax is NaN");
  if (tmin > tmax) throw fail("tmin > tmax");
}

}  // namespace

SceneSetup open_scene(const std::string& mesh_spec, const std::string& camera_path) {
  SceneSetup scene;
  if (is_builtin_spec(mesh_spec)) {
    BuiltinScene builtin = make_builtin(mesh_spec);
    scene.mesh = std::move(builtin.mesh);
    scene.camera = std::move(builtin.camera);
    scene.camera_origin = SceneSetup::CameraOrigin::builtin;
  } else {
    scene.mesh = load_mesh(mesh_spec);
    scene.camera_origin = SceneSetup::CameraOrigin::mesh_default;
  }
  if (!camera_path.empty()) {
    scene.camera = load_camera_file(camera_path);
    scene.camera_origin = SceneSetup::CameraOrigin::given;
  } else if (scene.camera_origin == SceneSetup::CameraOrigin::mesh_default) {
    scene.camera = default_camera(scene.mesh);
  }
  return scene;
}

gpu::Ray make_ray(glm::vec3 origin, glm::vec3 direction, float tmin, float tmax) {
  gpu::Ray r{};
  r.origin = glm::vec4(origin, tmin);
  r.direction = glm::vec4(direction, tmax);
  return r;
}

PixelOutsideViewport::PixelOutsideViewport(std::size_t index, glm::uvec2 pixel, glm::uvec2 viewport)
    : InputError(outside_text("pixel", pixel, viewport)), index(index), pixel(pixel),
      viewport(viewport) {}

std::string PixelOutsideViewport::worded(const std::string& name) const {
  return outside_text(name, pixel, viewport);
}

gpu::View validate(const PickRequest& request, const CameraSpec& camera) {
  const gpu::View view = validate(FrameRequest{request.time}, camera);
  for (std::size_t i = 0; i < request.pixels.size(); ++i) {
    const glm::uvec2 p = request.pixels[i];
    if (p.x >= camera.width || p.y >= camera.height)
      throw PixelOutsideViewport(i, p, {camera.width, camera.height});
  }
  return view;
}

void validate(const CastRequest& request) {
  for (std::size_t i = 0; i < request.rays.size(); ++i) check_ray(request.rays[i], i);
}

gpu::View validate(const FrameRequest& request, const CameraSpec& camera) {
  return make_gpu_view(view_frame_at(camera, request.time), camera);
}

}  // namespace vkpick
