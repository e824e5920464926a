// `vkpick pick`: the nearest hit under given pixels at one time of the camera animation.
#include <charconv>
#include <iostream>
#include <vector>

#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "core/errors.h"
#include "core/pick_output.h"

namespace vkpick::cli {

namespace {

struct PickOptions {
  SceneOptions scene;
  double time = 0.0;
  std::vector<std::string> pixels;
  std::string format = "json";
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
  std::vector<glm::uvec2> pixels;
  for (const auto& p : opts.pixels) pixels.push_back(parse_pixel(p));
  Scene scene = load_scene(opts.scene);
  const ViewFrame frame = view_frame_at(scene.camera, opts.time);
  const gpu::View view = make_gpu_view(frame, scene.camera);
  for (const auto& p : pixels) {
    if (p.x >= scene.camera.width || p.y >= scene.camera.height)
      throw InputError("pixel (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                       ") is outside the " + std::to_string(scene.camera.width) + "x" +
                       std::to_string(scene.camera.height) + " viewport");
  }
  auto caster = start_caster(opts.scene, scene.mesh);
  std::vector<gpu::Hit> hits(pixels.size());
  caster->cast_pixels(view, pixels, hits);
  check_validation(*caster);
  for (size_t i = 0; i < pixels.size(); ++i) {
    const PickRecord rec = make_pick_record(view, pixels[i], opts.time, hits[i]);
    if (opts.format == "text") {
      std::cout << pick_to_text(scene.mesh, rec) << "\n";
    } else {
      std::cout << pick_to_json(scene.mesh, rec).dump() << "\n";
    }
  }
}

}  // namespace

void add_pick_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<PickOptions>();
  CLI::App* cmd = app.add_subcommand("pick", "Nearest hit under pixels at one time");
  add_scene_options(*cmd, opts->scene, false);
  cmd->add_option("--time", opts->time, "Animation time tau in [0, duration] (default 0)");
  cmd->add_option("--pixel", opts->pixels, "Pixel X,Y; (0,0) is the top-left (repeatable)")
      ->required()
      ->allow_extra_args(false);
  cmd->add_option("--format", opts->format, "json (one object per line, default) or text")
      ->check(CLI::IsMember({"json", "text"}));
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_pick(*opts); }); });
}

}  // namespace vkpick::cli
