// One pick answer as users see it (the lines of `vkpick pick`, the service's hits): the
// engine's (t, prim, a, b) joined with the mesh (object, point, normal) and the ray.
#ifndef VKPICK_HOST_PICK_OUTPUT_H
#define VKPICK_HOST_PICK_OUTPUT_H

#include <nlohmann/json.hpp>
#include <string>

#include "core/mesh.h"
#include "shared/types.h"

namespace vkpick {

struct PickRecord {
  glm::uvec2 pixel;
  double time;
  glm::vec3 origin;     // the pixel ray, as the shader generated it
  glm::vec3 direction;
  gpu::Hit hit;
};

// The ray through a pixel, from the same shared code the shader runs.
PickRecord make_pick_record(const gpu::View& view, glm::uvec2 pixel, double time,
                            const gpu::Hit& hit);

// Fields: pixel, time, hit, triangle, object {id, name}, t, point, barycentric [a, b, c],
// normal (geometric, unit), ray {origin, direction}. A miss has hit = false and null for
// every hit field.
nlohmann::json pick_to_json(const Mesh& mesh, const PickRecord& pick);
std::string pick_to_text(const Mesh& mesh, const PickRecord& pick);

}  // namespace vkpick

#endif  // VKPICK_HOST_PICK_OUTPUT_H
