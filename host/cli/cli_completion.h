// `vkpick completion bash|zsh|fish`: a shell completion script generated from the CLI11
// definition of every command (docs/cli.md): the commands, their options and the values
// of the options that name them (--backend, --accel, --format, --images, --query...).
#ifndef VKPICK_HOST_CLI_COMPLETION_H
#define VKPICK_HOST_CLI_COMPLETION_H

#include <CLI/CLI.hpp>
#include <string>

namespace vkpick::cli {

// The scripts for app's commands; bash registers the function _vkpick for `vkpick`.
std::string bash_completion(CLI::App& app);
std::string zsh_completion(CLI::App& app);
std::string fish_completion(CLI::App& app);

// Adds `completion SHELL`, which prints the script for SHELL (bash, zsh or fish) of the
// commands `app` holds when it runs.
void add_completion_command(CLI::App& app, int& exit_code);

}  // namespace vkpick::cli

#endif  // VKPICK_HOST_CLI_COMPLETION_H
