// The answer to a command line CLI11 refuses: an unknown command or option is named, with
// the nearest known one when one is close ("unknown command 'pik'; did you mean 'pick'?"),
// and `vkpick` alone prints the usage with the list of commands (docs/cli.md).
#ifndef VKPICK_HOST_CLI_SUGGEST_H
#define VKPICK_HOST_CLI_SUGGEST_H

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

namespace vkpick::cli {

// The optimal string alignment distance of a and b: the fewest insertions, deletions,
// substitutions and swaps of two adjacent characters that make one the other, no
// character edited twice ("pik" to "pick": 1; "pixle" to "pixel": 1).
std::size_t edit_distance(const std::string& a, const std::string& b);

// The candidate nearest to `word` (the first of equals, in the candidates' order), if it
// is close: at most max(1, size / 3) edits of `word` without its leading dashes; else the
// one candidate that `word` (two characters or more) begins, if only one does.
std::optional<std::string> nearest(const std::string& word,
                                   const std::vector<std::string>& candidates);

// Prints what is wrong with the command line that app.parse refused with `e` and returns
// the exit code: 0 for --help and --version, else 2 (bad input). `argc`: the count of
// arguments, 1 when vkpick was run alone.
int answer_parse_error(CLI::App& app, const CLI::ParseError& e, int argc);

}  // namespace vkpick::cli

#endif  // VKPICK_HOST_CLI_SUGGEST_H
