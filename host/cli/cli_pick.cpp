// `vkpick pick`: the nearest hit under given pixels at one time of the camera animation;
// with --hits the first K or all hits along each pixel's ray, with --query any whether it
// hits anything (docs/conventions.md, "Queries").
#include <charconv>
#include <iostream>
#include <vector>

#include "base/errors.h"
#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "requests/executors.h"
#include "requests/pick_output.h"

namespace vkpick::cli {

namespace {

struct PickOptions {
  SceneOptions scene;
  double time = 0.0;
  std::vector<std::string> pixels;
  OutputFormat format = OutputFormat::json;
  QueryOptions query;
};

glm::uvec2 parse_pixel(const std::string& text) {
  const auto comma = text.find(',');
  auto bad = [&] {
    return InputError("bad --pixel '" + text + "': expected X,Y with non-negative integers");
  };
  if (comma == std::string::npos) throw bad();
  auto parse = [&](const char* b, const char* e) {
    uint32_t v = 0;
    auto [p, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || p != e || b == e) throw bad();
    return v;
  };
  const char* s = text.data();
  return {parse(s, s + comma), parse(s + comma + 1, s + text.size())};
}

void run_pick(const PickOptions& opts) {
  PickRequest request{opts.time, {}, hits_spec(opts.query)};
  for (const auto& p : opts.pixels) request.pixels.push_back(parse_pixel(p));
  Scene scene = load_scene(opts.scene);
  const gpu::View view = validate(request, scene.camera);
  // An animated scene is cast as its triangles at the pick's time.
  if (scene.moves()) scene.mesh = scene.mesh_at(request.time);
  auto caster = start_scene_caster(opts.scene, scene, request.time, scene.mesh);
  std::vector<gpu::Hit> hits(request.pixels.size() * request.hits.query().slots);
  execute(*caster, view, request, hits);
  check_validation(*caster);
  for (const PickRecord& rec : pick_records(view, request, hits)) {
    if (opts.format == OutputFormat::text) {
      std::cout << pick_to_text(scene.mesh, rec) << "\n";
    } else {
      std::cout << pick_to_json(scene.mesh, rec).dump() << "\n";
    }
  }
}

}  // namespace

void add_pick_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<PickOptions>();
  CLI::App* cmd = add_scene_command(
      app, "pick", "Nearest hit (or K, all, any) under pixels at one time", opts->scene);
  add_time_option(*cmd, opts->time);
  cmd->add_option("--pixel", opts->pixels, "Pixel X,Y; (0,0) is the top-left (repeatable)")
      ->required()
      ->allow_extra_args(false);
  add_enum_option(*cmd, "--format", opts->format, kOutputFormats,
                  "json (one object per line, default) or text");
  add_query_options(*cmd, opts->query);
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_pick(*opts); }); });
}

}  // namespace vkpick::cli
