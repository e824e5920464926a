// What the completion scripts, the manual page and the unknown-word suggestions read from
// the CLI11 definition of vkpick: its visible commands, their options and the values an
// option takes. Each is read from the definition itself, so that they follow every change
// of a command's options.
#ifndef VKPICK_HOST_CLI_DEFINITION_H
#define VKPICK_HOST_CLI_DEFINITION_H

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace vkpick::cli {

// The commands `vkpick --help` lists, in the order it lists them (a command of the empty
// group, such as `vkpick manpage`, is hidden).
std::vector<CLI::App*> visible_commands(CLI::App& app);

// The options (with a name: not positional) and the positional arguments that a command's
// --help lists, in its order.
std::vector<CLI::Option*> visible_options(CLI::App& cmd);
std::vector<CLI::Option*> positionals(CLI::App& cmd);

// Every name of an option ("-h", "--help"), short names first.
std::vector<std::string> option_names(const CLI::Option& opt);

// True for a flag (an option that takes no value).
bool is_flag(const CLI::Option& opt);

// True for an option given more than once (--pixel X,Y --pixel X,Y), or a positional
// that takes several values.
bool is_repeatable(const CLI::Option& opt);

// The values an option takes where it names them, as its help shows them: the set `{a,b}`
// after its type, which add_enum_option (cli_common.h), CLI::IsMember and
// add_choice_list_option write. `list`: a comma-separated list of them.
struct Choices {
  std::vector<std::string> values;
  bool list = false;
};
Choices option_choices(const CLI::Option& opt);

// An option whose value is a comma-separated list of `values` (--images ids,depth). The
// option's help shows the set; the command checks the list itself (so that a bad value is
// named as its other bad input is).
CLI::Option* add_choice_list_option(CLI::App& cmd, const std::string& flag, std::string& target,
                                    const std::vector<std::string>& values,
                                    const std::string& help);

// True for an option whose value is free text (type TEXT, no named values), which may be
// a file name: the zsh and fish completions offer file names for it, and nothing for a
// number, a size or a count.
bool may_name_file(const CLI::Option& opt);

// The first part of a help text, for the one-line descriptions of the zsh and fish
// completions: up to the first "; " or ": " outside parentheses, and at most max_chars
// (cut at a space).
std::string short_help(const std::string& help, std::size_t max_chars = 60);

}  // namespace vkpick::cli

#endif  // VKPICK_HOST_CLI_DEFINITION_H
