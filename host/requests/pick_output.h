// One pick answer as users see it (the lines of `vkpick pick`, the service's hits): the
// engine's (t, prim, a, b) joined with the mesh (object, point, normal) and the ray; and a
// selection's answer (`vkpick select`, the service's and Python's select).
#ifndef VKPICK_HOST_REQUESTS_PICK_OUTPUT_H
#define VKPICK_HOST_REQUESTS_PICK_OUTPUT_H

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "requests/requests.h"
#include "scene/mesh.h"
#include "shared/types.h"

namespace vkpick {

struct PickRecord {
  glm::uvec2 pixel;
  double time;
  glm::vec3 origin;  // the pixel ray, as the shader generated it
  glm::vec3 direction;
  gpu::Hit hit;  // the nearest hit (HitsSpec::Mode::any: some accepted hit)
  // What was asked (requests.h). For a list: its hits, nearest first, and whether
  // max_hits cut it.
  HitsSpec::Mode mode = HitsSpec::Mode::nearest;
  std::vector<gpu::Hit> hits;
  bool truncated = false;
};

// What a hit means on the mesh: the point from the barycentrics (on the triangle itself;
// o + t d agrees to rounding), the geometric normal (unit) and the object id. `hit` must
// be a hit (prim >= 0). `point` is an offset from the mesh's origin, in float; `world` is
// origin + v0 + a (v1 - v0) + b (v2 - v0) of the stored floats, in double.
struct HitDetail {
  glm::vec3 point;
  glm::dvec3 world;
  glm::vec3 normal;
  std::uint32_t object;
};
HitDetail hit_detail(const Mesh& mesh, const gpu::Hit& hit);

// The ray through a pixel, from the same shared code the shader runs.
PickRecord make_pick_record(const gpu::View& view, glm::uvec2 pixel, double time,
                            const gpu::Hit& hit);

// Fields: pixel, time, hit, triangle, object {id, name}, t, point, barycentric [a, b, c],
// normal (geometric, unit), ray {origin, direction}. point and the ray's origin are world
// coordinates: for a mesh with origin (0, 0, 0) the floats (shortest decimal), else
// HitDetail::world and origin + ray origin in double (shortest decimal of the double). A miss has
// hit = false and null for every hit field. A list (--hits) adds hits [{triangle, object, t, point,
// barycentric, normal, shared}] (and truncated, for all); an any-hit pick has only pixel, time, hit
// and ray.
nlohmann::json pick_to_json(const Mesh& mesh, const PickRecord& pick);
// One line for the nearest hit (or "miss"; an any-hit pick: "hit" or "miss"). A list adds
// "; N hits" (and "(truncated: ...)") to it and one indented line "  hit J: ..." for each
// hit after the nearest, "(shared)" when its t is the one before's.
std::string pick_to_text(const Mesh& mesh, const PickRecord& pick);

struct Selection;  // requests/executors.h

// Fields: time, pixels (selected), background (of them, those that hit nothing), objects
// [{id, name, pixels}] and triangles [{triangle, object, pixels}], in the selection's order;
// select-through adds through (true), max_hits and truncated (pixels whose list it cut).
nlohmann::json selection_to_json(const Mesh& mesh, const Selection& selection);

}  // namespace vkpick

#endif  // VKPICK_HOST_REQUESTS_PICK_OUTPUT_H
