// The vkpick subcommands; each registers itself on the application and sets the exit
// code when it runs.
#ifndef VKPICK_HOST_CLI_COMMANDS_H
#define VKPICK_HOST_CLI_COMMANDS_H

#include <CLI/CLI.hpp>

namespace vkpick::cli {

void add_pick_command(CLI::App& app, int& exit_code);
void add_select_command(CLI::App& app, int& exit_code);
void add_devices_command(CLI::App& app, int& exit_code);
void add_serve_command(CLI::App& app, int& exit_code);
void add_cast_command(CLI::App& app, int& exit_code);
void add_frames_command(CLI::App& app, int& exit_code);
void add_merge_manifests_command(CLI::App& app, int& exit_code);
void add_info_command(CLI::App& app, int& exit_code);

}  // namespace vkpick::cli

#endif  // VKPICK_HOST_CLI_COMMANDS_H
