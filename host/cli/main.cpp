// vkpick: what is under this pixel, at this time of the camera animation?
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "cli/cli_completion.h"
#include "cli/cli_manpage.h"
#include "cli/cli_suggest.h"
#include "version.h"
#include "vkpick_engine.h"

int main(int argc, char** argv) {
  CLI::App app{
      "vkpick: headless GPU picking. The nearest triangle under each pixel of a "
      "moving camera, cast by a Vulkan compute shader.\nConventions: docs/conventions.md"};
  const std::string version = std::string("vkpick ") + VKPICK_VERSION;
  app.set_version_flag("--version", version + " (engine " + vkp_version() + ")");
  app.require_subcommand(1);
  int exit_code = vkpick::cli::kExitOk;
  vkpick::cli::add_pick_command(app, exit_code);
  vkpick::cli::add_select_command(app, exit_code);
  vkpick::cli::add_devices_command(app, exit_code);
  vkpick::cli::add_serve_command(app, exit_code);
  vkpick::cli::add_cast_command(app, exit_code);
  vkpick::cli::add_frames_command(app, exit_code);
  vkpick::cli::add_merge_manifests_command(app, exit_code);
  vkpick::cli::add_info_command(app, exit_code);
  vkpick::cli::add_completion_command(app, exit_code);
  vkpick::cli::add_manpage_command(app, exit_code, version);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return vkpick::cli::answer_parse_error(app, e, argc);  // help, version or what is wrong
  }
  return exit_code;
}
