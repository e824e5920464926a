// `vkpick select`: the objects and triangles seen in a rectangle or polygon of pixels at one
// time of the camera animation, each with its pixel count.
#include <charconv>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "base/errors.h"
#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "requests/executors.h"
#include "requests/pick_output.h"

namespace vkpick::cli {

namespace {

struct SelectOptions {
  SceneOptions scene;
  double time = 0.0;
  std::string rect, polygon;
  bool through = false;
  std::uint32_t max_hits = kDefaultMaxHits;
};

// One number of an option's text, all of [b, e) (from_chars takes no sign "+" or spaces).
template <class T>
bool parse_number(const char* b, const char* e, T& out) {
  auto [p, ec] = std::from_chars(b, e, out);
  return ec == std::errc() && p == e && b != e;
}

SelectRequest::Rect parse_rect(const std::string& text) {
  auto bad = [&] {
    return InputError("bad --rect '" + printable(text) + "': expected X0,Y0,X1,Y1 with integers");
  };
  std::int64_t v[4];
  std::size_t start = 0;
  for (int k = 0; k < 4; ++k) {
    const std::size_t end = k < 3 ? text.find(',', start) : text.size();
    if (end == std::string::npos) throw bad();
    if (!parse_number(text.data() + start, text.data() + end, v[k])) throw bad();
    start = end + 1;
  }
  return {v[0], v[1], v[2], v[3]};
}

SelectRequest::Polygon parse_polygon(const std::string& text) {
  SelectRequest::Polygon polygon;
  std::istringstream words(text);
  std::string vertex;
  while (words >> vertex) {
    const auto comma = vertex.find(',');
    glm::dvec2 v;
    if (comma == std::string::npos || !parse_number(vertex.data(), vertex.data() + comma, v.x) ||
        !parse_number(vertex.data() + comma + 1, vertex.data() + vertex.size(), v.y))
      throw InputError("bad --polygon vertex '" + printable(vertex) +
                       "': expected X,Y with numbers, vertices separated by spaces");
    polygon.push_back(v);
  }
  return polygon;
}

void run_select(const SelectOptions& opts) {
  if (opts.rect.empty() == opts.polygon.empty())
    throw InputError("give exactly one of --rect X0,Y0,X1,Y1 and --polygon \"X,Y X,Y ...\"");
  SelectRequest request{opts.time, {}};
  request.through = opts.through;
  request.max_hits = opts.max_hits;
  if (!opts.rect.empty()) {
    request.region = parse_rect(opts.rect);
  } else {
    request.region = parse_polygon(opts.polygon);
  }
  Scene scene = load_scene(opts.scene);
  const SelectArea area = validate(request, scene.camera);
  // An animated scene is cast as its triangles at the selection's time.
  if (scene.moves()) scene.mesh = scene.mesh_at(request.time);
  auto caster = start_scene_caster(opts.scene, scene, request.time, scene.mesh);
  const Selection selection = execute(*caster, area, request, scene.mesh.triangle_object);
  check_validation(*caster);
  std::cout << selection_to_json(scene.mesh, selection).dump() << "\n";
}

}  // namespace

void add_select_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<SelectOptions>();
  CLI::App* cmd = add_scene_command(
      app, "select",
      "Objects and triangles seen in a pixel rectangle or polygon at one time, by pixel count",
      opts->scene);
  add_time_option(*cmd, opts->time);
  cmd->add_option("--rect", opts->rect,
                  "X0,Y0,X1,Y1: the pixels X0..X1 x Y0..Y1, inclusive, clipped to the viewport");
  cmd->add_option("--polygon", opts->polygon,
                  "\"X,Y X,Y ...\": the pixels whose centre is inside the polygon (at least 3 "
                  "vertices in pixel coordinates; even-odd rule, docs/conventions.md)");
  CLI::Option* through = cmd->add_flag(
      "--through", opts->through,
      "Count every triangle and object a pixel's ray hits at any depth (each once per "
      "pixel), not only the nearest");
  cmd->add_option("--max-hits", opts->max_hits,
                  "With --through: the hits kept per pixel, 1..1023 (default 64); the answer's "
                  "truncated counts the pixels with more")
      ->needs(through);
  cmd->footer(
      "Exactly one of --rect and --polygon. Prints one JSON object: time, pixels, "
      "background (pixels that hit nothing), objects [{id, name, pixels}] and "
      "triangles [{triangle, object, pixels}], most pixels first; with --through also "
      "through, max_hits and truncated.");
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_select(*opts); }); });
}

}  // namespace vkpick::cli
