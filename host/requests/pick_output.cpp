#include "requests/pick_output.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "base/json_text.h"
#include "requests/executors.h"
#include "shared/raytrace.h"

namespace vkpick {

PickRecord make_pick_record(const gpu::View& view, glm::uvec2 pixel, double time,
                            const gpu::Hit& hit) {
  PickRecord rec{};
  rec.pixel = pixel;
  rec.time = time;
  rec.hit = hit;
  float depth_scale = 0.0f;
  gpu::pixel_ray(view, pixel.x, pixel.y, rec.origin, rec.direction, depth_scale);
  return rec;
}

HitDetail hit_detail(const Mesh& mesh, const gpu::Hit& hit) {
  const glm::uvec3 tri = mesh.triangles.at(static_cast<size_t>(hit.prim));
  const glm::vec3 v0 = mesh.vertices[tri.x], v1 = mesh.vertices[tri.y], v2 = mesh.vertices[tri.z];
  HitDetail d{};
  d.point = v0 + hit.a * (v1 - v0) + hit.b * (v2 - v0);
  const glm::dvec3 w0(v0);
  d.world = mesh.origin + w0 + double(hit.a) * (glm::dvec3(v1) - w0) +
            double(hit.b) * (glm::dvec3(v2) - w0);
  d.normal = geometric_normal(mesh, static_cast<uint32_t>(hit.prim));
  d.object = mesh.triangle_object.at(static_cast<size_t>(hit.prim));
  return d;
}

namespace {

bool at_zero(const Mesh& mesh) {
  return mesh.origin == glm::dvec3(0.0);
}

nlohmann::json point_of(const Mesh& mesh, const HitDetail& d) {
  if (at_zero(mesh)) return vec_json(d.point);
  return nlohmann::json::array({d.world.x, d.world.y, d.world.z});
}

// The fields of a hit (prim >= 0) into j.
void hit_fields(const Mesh& mesh, const gpu::Hit& hit, nlohmann::json& j) {
  const HitDetail d = hit_detail(mesh, hit);
  j["triangle"] = hit.prim;
  j["object"] = {{"id", d.object}, {"name", mesh.object_names.at(d.object)}};
  j["t"] = shortest(hit.t);
  j["point"] = point_of(mesh, d);
  const float c = 1.0f - hit.a - hit.b;
  j["barycentric"] = {shortest(hit.a), shortest(hit.b), shortest(c)};
  j["normal"] = vec_json(d.normal);
}

}  // namespace

nlohmann::json pick_to_json(const Mesh& mesh, const PickRecord& pick) {
  nlohmann::json j;
  j["pixel"] = {pick.pixel.x, pick.pixel.y};
  j["time"] = pick.time;
  const bool hit = pick.hit.prim >= 0;
  j["hit"] = hit;
  if (pick.mode != HitsSpec::Mode::any) {
    if (hit) {
      hit_fields(mesh, pick.hit, j);
    } else {
      for (const char* key : {"triangle", "object", "t", "point", "barycentric", "normal"})
        j[key] = nullptr;
    }
  }
  if (pick.mode == HitsSpec::Mode::first_k || pick.mode == HitsSpec::Mode::all) {
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t k = 0; k < pick.hits.size(); ++k) {
      nlohmann::json h;
      hit_fields(mesh, pick.hits[k], h);
      h["shared"] = k > 0 && pick.hits[k].t == pick.hits[k - 1].t;
      list.push_back(std::move(h));
    }
    j["hits"] = std::move(list);
    if (pick.mode == HitsSpec::Mode::all) j["truncated"] = pick.truncated;
  }
  j["ray"] = {{"origin", point_json(mesh.origin, pick.origin)},
              {"direction", vec_json(pick.direction)}};
  return j;
}

namespace {

// "triangle 3 of object 1 'name', t = ..., point (...), barycentric (...)" of a hit.
std::string hit_text(const Mesh& mesh, const gpu::Hit& hit) {
  char buf[448];
  const HitDetail d = hit_detail(mesh, hit);
  // Away from the origin, the world point's shortest decimals (%g keeps 6 digits).
  char point[96];
  if (at_zero(mesh))
    std::snprintf(point, sizeof point, "%g, %g, %g", d.point.x, d.point.y, d.point.z);
  else
    std::snprintf(point, sizeof point, "%s, %s, %s", shortest_text(d.world.x).c_str(),
                  shortest_text(d.world.y).c_str(), shortest_text(d.world.z).c_str());
  std::snprintf(buf, sizeof buf,
                "triangle %d of object %u '%.200s', t = %g, point (%s), barycentric (%g, %g, %g)",
                hit.prim, d.object, mesh.object_names.at(d.object).c_str(), hit.t, point, hit.a,
                hit.b, 1.0f - hit.a - hit.b);
  return buf;
}

}  // namespace

std::string pick_to_text(const Mesh& mesh, const PickRecord& pick) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "pixel (%u, %u) at time %g: ", pick.pixel.x, pick.pixel.y,
                pick.time);
  std::string line = buf;
  if (pick.mode == HitsSpec::Mode::any) return line + (pick.hit.prim >= 0 ? "hit" : "miss");
  line += pick.hit.prim < 0 ? std::string("miss") : hit_text(mesh, pick.hit);
  if (pick.mode == HitsSpec::Mode::first_k || pick.mode == HitsSpec::Mode::all) {
    // A list: its size on the first line (which is the nearest hit), then one indented
    // line for each hit after the nearest.
    line += "; " + std::to_string(pick.hits.size()) + (pick.hits.size() == 1 ? " hit" : " hits");
    if (pick.truncated) line += " (truncated: more than --max-hits)";
    for (std::size_t k = 1; k < pick.hits.size(); ++k) {
      line += "\n  hit " + std::to_string(k) + ": " + hit_text(mesh, pick.hits[k]);
      if (pick.hits[k].t == pick.hits[k - 1].t) line += " (shared)";
    }
  }
  return line;
}

nlohmann::json selection_to_json(const Mesh& mesh, const Selection& selection) {
  nlohmann::json objects = nlohmann::json::array(), triangles = nlohmann::json::array();
  for (const Selection::Object& o : selection.objects)
    objects.push_back({{"id", o.id}, {"name", mesh.object_names.at(o.id)}, {"pixels", o.pixels}});
  for (const Selection::Triangle& t : selection.triangles)
    triangles.push_back({{"triangle", t.triangle}, {"object", t.object}, {"pixels", t.pixels}});
  nlohmann::json j;
  j["time"] = selection.time;
  j["pixels"] = selection.pixels;
  j["background"] = selection.background;
  j["objects"] = std::move(objects);
  j["triangles"] = std::move(triangles);
  if (selection.through) {
    j["through"] = true;
    j["max_hits"] = selection.max_hits;
    j["truncated"] = selection.truncated;
  }
  return j;
}

}  // namespace vkpick
