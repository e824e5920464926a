// The manual page vkpick(1), generated from the CLI11 definition of every command: one
// section a command, with its synopsis and options as --help describes them. The build
// writes it with the hidden command `vkpick manpage` and `cmake --install` puts it in
// share/man/man1 (docs/cli.md).
#ifndef VKPICK_HOST_CLI_MANPAGE_H
#define VKPICK_HOST_CLI_MANPAGE_H

#include <CLI/CLI.hpp>
#include <string>

namespace vkpick::cli {

// The page in roff (man macros) for app's commands; `version` goes in its header.
std::string manpage(CLI::App& app, const std::string& version);

// Adds the hidden `manpage`, which prints the page of the commands `app` holds when it runs.
void add_manpage_command(CLI::App& app, int& exit_code, const std::string& version);

}  // namespace vkpick::cli

#endif  // VKPICK_HOST_CLI_MANPAGE_H
