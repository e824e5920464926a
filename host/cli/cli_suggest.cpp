#include "cli/cli_suggest.h"

#include <algorithm>
#include <iostream>
#include <numeric>

#include "cli/cli_common.h"
#include "cli/cli_definition.h"

namespace vkpick::cli {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  // d[i][j]: the distance of a's first i characters and b's first j, one row a time
  // (the swap looks two rows back).
  const std::size_t n = b.size();
  std::vector<std::size_t> before(n + 1), prev(n + 1), row(n + 1);
  std::iota(prev.begin(), prev.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    row[0] = i;
    for (std::size_t j = 1; j <= n; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      row[j] = std::min({prev[j] + 1, row[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        row[j] = std::min(row[j], before[j - 2] + 1);
    }
    before.swap(prev);
    prev.swap(row);
  }
  return prev[n];
}

namespace {

std::string without_dashes(const std::string& word) {
  return word.substr(std::min(word.find_first_not_of('-'), word.size()));
}

}  // namespace

std::optional<std::string> nearest(const std::string& word,
                                   const std::vector<std::string>& candidates) {
  const std::string bare = without_dashes(word);
  const std::size_t cutoff = std::max<std::size_t>(1, bare.size() / 3);
  std::optional<std::string> best;
  std::size_t best_distance = cutoff + 1;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(bare, without_dashes(c));
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  if (best || bare.size() < 2) return best;
  // A word that begins one candidate only (merge: merge-manifests) names it.
  for (const auto& c : candidates) {
    if (without_dashes(c).rfind(bare, 0) != 0) continue;
    if (best) return std::nullopt;
    best = c;
  }
  return best;
}

namespace {

std::string command_list(CLI::App& app) {
  std::string list;
  for (CLI::App* cmd : visible_commands(app)) list += (list.empty() ? "" : ", ") + cmd->get_name();
  return list;
}

std::vector<std::string> all_option_names(CLI::App& cmd) {
  std::vector<std::string> names;
  for (CLI::Option* opt : visible_options(cmd))
    for (auto& name : option_names(*opt)) names.push_back(std::move(name));
  return names;
}

// The option a leftover argument names ("--pixle=1,1": --pixle), or "" for a value.
std::string option_word(const std::string& arg) {
  if (arg.size() < 2 || arg[0] != '-' || arg == "--") return {};
  return arg.substr(0, arg.find('='));
}

std::string unknown_option(CLI::App& cmd, const std::string& word, const std::string& otherwise) {
  std::string text = "unknown option '" + word + "'";
  if (const auto near = nearest(word, all_option_names(cmd)))
    return text + "; did you mean '" + *near + "'?";
  return text + otherwise;
}

// The message for the first argument no command took, if it is an option or a command:
// other leftovers (a second value of an option that takes one) keep CLI11's message.
std::optional<std::string> unknown_word(CLI::App& app) {
  const std::vector<std::string> top = app.remaining(false);
  if (!top.empty()) {
    const std::string& arg = top.front();
    if (const std::string word = option_word(arg); !word.empty())
      return unknown_option(app, word,
                            "; a command's options follow it (vkpick COMMAND " + word +
                                " ...); the commands: " + command_list(app));
    std::vector<std::string> names;
    for (CLI::App* cmd : visible_commands(app)) names.push_back(cmd->get_name());
    std::string text = "unknown command '" + arg + "'";
    if (const auto near = nearest(arg, names)) return text + "; did you mean '" + *near + "'?";
    return text + "; the commands: " + command_list(app) + " (vkpick --help describes them)";
  }
  for (CLI::App* cmd : app.get_subcommands()) {
    for (const std::string& arg : cmd->remaining(false)) {
      if (const std::string word = option_word(arg); !word.empty())
        return unknown_option(*cmd, word,
                              " (vkpick " + cmd->get_name() + " --help lists its options)");
    }
  }
  return std::nullopt;
}

}  // namespace

int answer_parse_error(CLI::App& app, const CLI::ParseError& e, int argc) {
  if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
    app.exit(e);  // --help, --version
    return kExitOk;
  }
  if (argc <= 1) {
    std::cerr << app.help();
    return kExitInput;
  }
  if (const auto message = unknown_word(app)) {
    std::cerr << "vkpick: error: " << *message << "\n";
    return kExitInput;
  }
  app.exit(e);
  return kExitInput;
}

}  // namespace vkpick::cli
