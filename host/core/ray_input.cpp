#include "core/ray_input.h"

#include <cmath>
#include <string>

#include "core/errors.h"

namespace vkpick {

namespace {

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool has_nan(glm::vec3 v) { return std::isnan(v.x) || std::isnan(v.y) || std::isnan(v.z); }

}  // namespace

gpu::Ray make_ray(glm::vec3 origin, glm::vec3 direction, float tmin, float tmax,
                  std::size_t index) {
  // The message is built only on failure: this runs once per ray of large NPY files.
  auto fail = [index](const std::string& why) {
    return InputError("ray " + std::to_string(index) + ": " + why);
  };
  auto check = [&](glm::vec3 v, const char* name) {
    if (has_nan(v)) throw fail(std::string(name) + " has a NaN");
    if (!finite(v)) throw fail(std::string(name) + " is not finite");
  };
  check(origin, "origin");
  check(direction, "direction");
  if (direction == glm::vec3(0.0f)) throw fail("direction is zero");
  if (std::isnan(tmin)) throw fail("tmin is NaN");
  if (std::isnan(tmax)) throw fail("tmax is NaN");
  if (tmin > tmax) throw fail("tmin > tmax");
  gpu::Ray r{};
  r.origin = glm::vec4(origin, tmin);
  r.direction = glm::vec4(direction, tmax);
  return r;
}

}  // namespace vkpick
