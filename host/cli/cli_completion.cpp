#include "cli/cli_completion.h"

#include <iostream>
#include <sstream>

#include "cli/cli_common.h"
#include "cli/cli_definition.h"

namespace vkpick::cli {

namespace {

enum class Shell { bash, zsh, fish };
inline constexpr std::pair<const char*, Shell> kShells[] = {
    {"bash", Shell::bash}, {"zsh", Shell::zsh}, {"fish", Shell::fish}};

// `text` in single quotes for bash and zsh.
std::string sh_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string join(const std::vector<std::string>& words, const std::string& sep = " ") {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : sep) + w;
  return out;
}

std::vector<std::string> command_names(CLI::App& app) {
  std::vector<std::string> names;
  for (CLI::App* cmd : visible_commands(app)) names.push_back(cmd->get_name());
  return names;
}

std::vector<std::string> all_names(const std::vector<CLI::Option*>& options) {
  std::vector<std::string> names;
  for (const CLI::Option* opt : options)
    for (auto& n : option_names(*opt)) names.push_back(std::move(n));
  return names;
}

// The type part of an option's type name ("WxH" of "WxH", "TEXT" of "TEXT:{a,b}").
std::string value_name(const CLI::Option& opt) {
  const std::string type = opt.get_type_name();
  return type.substr(0, type.find(':'));
}

// bash: the case arm of one command, completing its option names, the values of the
// options that take one, and its first positional argument's values.
void bash_command(std::ostream& out, CLI::App& cmd) {
  const auto options = visible_options(cmd);
  out << "    " << cmd.get_name() << ")\n      case $prev in\n";
  std::vector<std::string> free_values;  // options whose values are file names or free text
  for (const CLI::Option* opt : options) {
    if (is_flag(*opt)) continue;
    const Choices choices = option_choices(*opt);
    const std::string names = join(option_names(*opt), "|");
    if (choices.values.empty()) {
      free_values.push_back(names);
    } else {
      out << "        " << names << ") _vkpick_values " << sh_quote(join(choices.values))
          << " \"$cur\"" << (choices.list ? " list" : "") << "; return ;;\n";
    }
  }
  if (!free_values.empty())
    out << "        " << join(free_values, "|")
        << ") return ;;  # file names (complete -o default)\n";
  out << "      esac\n";
  const auto args = positionals(cmd);
  const Choices arg_choices = args.empty() ? Choices{} : option_choices(*args.front());
  out << "      if [[ $cur == -* ]]" << (args.empty() ? " || [[ -z $cur ]]" : "") << "; then\n"
      << "        _vkpick_values " << sh_quote(join(all_names(options))) << " \"$cur\"\n";
  if (!arg_choices.values.empty())
    out << "      else\n        _vkpick_values " << sh_quote(join(arg_choices.values))
        << " \"$cur\"\n";
  out << "      fi ;;\n";
}

}  // namespace

std::string bash_completion(CLI::App& app) {
  std::ostringstream out;
  out << "# bash completion of vkpick, generated from its command definitions by `vkpick "
         "completion bash`\n"
         "# (docs/cli.md). Installed as share/bash-completion/completions/vkpick; or source "
         "it.\n\n"
         "# COMPREPLY: the words of $1 that begin with $2; with $3 = list, $2 is a\n"
         "# comma-separated list and its last item is completed.\n"
         "_vkpick_values() {\n"
         "  local cur=$2 prefix=\n"
         "  if [[ $3 == list && $cur == *,* ]]; then prefix=${cur%,*},; cur=${cur##*,}; fi\n"
         "  COMPREPLY=($(compgen -P \"$prefix\" -W \"$1\" -- \"$cur\"))\n"
         "}\n\n"
         "_vkpick() {\n"
         "  local cur=${COMP_WORDS[COMP_CWORD]} prev= cmd= i\n"
         "  (( COMP_CWORD > 0 )) && prev=${COMP_WORDS[COMP_CWORD-1]}\n"
         "  # --option=value: bash splits the word at the '='.\n"
         "  if [[ $cur == = ]]; then cur=\n"
         "  elif [[ $prev == = ]] && (( COMP_CWORD > 1 )); then prev=${COMP_WORDS[COMP_CWORD-2]}\n"
         "  fi\n"
         "  # vkpick's own options take no value: the first other word is the command.\n"
         "  for ((i = 1; i < COMP_CWORD; i++)); do\n"
         "    case ${COMP_WORDS[i]} in -*) ;; *) cmd=${COMP_WORDS[i]}; break ;; esac\n"
         "  done\n"
         "  COMPREPLY=()\n"
         "  case $cmd in\n"
         "    '')\n"
         "      if [[ $cur == -* ]]; then _vkpick_values "
      << sh_quote(join(all_names(visible_options(app)))) << " \"$cur\"\n"
      << "      else _vkpick_values " << sh_quote(join(command_names(app))) << " \"$cur\"\n"
      << "      fi ;;\n";
  for (CLI::App* cmd : visible_commands(app)) bash_command(out, *cmd);
  out << "  esac\n}\n\ncomplete -o default -F _vkpick vkpick\n";
  return out.str();
}

namespace {

// zsh: `text` inside an _arguments description ([...]) or message (:...:).
std::string zsh_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '[' || c == ']' || c == ':' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

// zsh: the _arguments specs of a command's options and positional arguments.
std::vector<std::string> zsh_specs(CLI::App& cmd) {
  std::vector<std::string> specs;
  for (const CLI::Option* opt : visible_options(cmd)) {
    const std::string help = "[" + zsh_escape(short_help(opt->get_description())) + "]";
    std::string action;
    if (!is_flag(*opt)) {
      const Choices choices = option_choices(*opt);
      if (choices.values.empty()) {
        action = may_name_file(*opt) ? "_files" : " ";
      } else if (choices.list) {
        action = "_values -s , " + zsh_escape(value_name(*opt)) + " " + join(choices.values);
      } else {
        action = "(" + join(choices.values) + ")";
      }
      action = ":" + zsh_escape(value_name(*opt)) + ":" + action;
    }
    for (const std::string& name : option_names(*opt)) {
      const bool long_name = name.rfind("--", 0) == 0;
      specs.push_back(sh_quote((is_repeatable(*opt) ? "*" : "") + name +
                               (long_name && !is_flag(*opt) ? "=" : "") + help + action));
    }
  }
  int index = 1;
  for (const CLI::Option* arg : positionals(cmd)) {
    const Choices choices = option_choices(*arg);
    const std::string action = choices.values.empty() ? "_files" : "(" + join(choices.values) + ")";
    const std::string where = is_repeatable(*arg) ? "*" : std::to_string(index++);
    specs.push_back(sh_quote(where + ":" + zsh_escape(arg->get_name()) + ":" + action));
  }
  return specs;
}

}  // namespace

std::string zsh_completion(CLI::App& app) {
  std::ostringstream out;
  out << "#compdef vkpick\n"
         "# zsh completion of vkpick, generated from its command definitions by `vkpick "
         "completion zsh`\n"
         "# (docs/cli.md). Installed as share/zsh/site-functions/_vkpick.\n\n"
         "_vkpick() {\n"
         "  local curcontext=$curcontext state line\n"
         "  local -a commands\n"
         "  _arguments -C \\\n";
  for (const std::string& spec : zsh_specs(app)) out << "    " << spec << " \\\n";
  out << "    '1:command:->command' \\\n"
         "    '*::argument:->argument' && return 0\n"
         "  case $state in\n"
         "    command)\n"
         "      commands=(\n";
  for (CLI::App* cmd : visible_commands(app))
    out << "        "
        << sh_quote(cmd->get_name() + ":" + zsh_escape(short_help(cmd->get_description()))) << "\n";
  out << "      )\n"
         "      _describe -t commands command commands ;;\n"
         "    argument)\n"
         "      case $line[1] in\n";
  for (CLI::App* cmd : visible_commands(app)) {
    out << "        " << cmd->get_name() << ")\n          _arguments";
    for (const std::string& spec : zsh_specs(*cmd)) out << " \\\n            " << spec;
    out << " ;;\n";
  }
  out << "      esac ;;\n"
         "  esac\n"
         "}\n\n"
         "if [[ $funcstack[1] == _vkpick ]]; then _vkpick \"$@\"; else compdef _vkpick vkpick; "
         "fi\n";
  return out.str();
}

namespace {

// fish: `text` in single quotes.
std::string fish_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'' || c == '\\') out += '\\';
    out += c;
  }
  return out + "'";
}

// fish: the complete lines of one option, offered while `condition` holds.
void fish_option(std::ostream& out, const CLI::Option& opt, const std::string& condition) {
  out << "complete -c vkpick -n " << fish_quote(condition);
  for (const auto& s : opt.get_snames()) out << " -s " << s;
  for (const auto& l : opt.get_lnames()) out << " -l " << l;
  if (!is_flag(opt)) {
    const Choices choices = option_choices(opt);
    if (choices.values.empty()) {
      out << (may_name_file(opt) ? " -r -F" : " -x");
    } else if (choices.list) {
      out << " -x -a "
          << fish_quote("(__fish_complete_list , \"string split , " + join(choices.values, ",") +
                        "\")");
    } else {
      out << " -x -a " << fish_quote(join(choices.values));
    }
  }
  out << " -d " << fish_quote(short_help(opt.get_description())) << "\n";
}

}  // namespace

std::string fish_completion(CLI::App& app) {
  std::ostringstream out;
  out << "# fish completion of vkpick, generated from its command definitions by `vkpick "
         "completion fish`\n"
         "# (docs/cli.md). Installed as share/fish/vendor_completions.d/vkpick.fish.\n\n"
         "complete -c vkpick -f\n";
  const std::string top = "__fish_use_subcommand";
  for (CLI::App* cmd : visible_commands(app))
    out << "complete -c vkpick -n " << top << " -a " << cmd->get_name() << " -d "
        << fish_quote(short_help(cmd->get_description())) << "\n";
  for (const CLI::Option* opt : visible_options(app)) fish_option(out, *opt, top);
  for (CLI::App* cmd : visible_commands(app)) {
    const std::string in_cmd = "__fish_seen_subcommand_from " + cmd->get_name();
    for (const CLI::Option* opt : visible_options(*cmd)) fish_option(out, *opt, in_cmd);
    for (const CLI::Option* arg : positionals(*cmd)) {
      const Choices choices = option_choices(*arg);
      out << "complete -c vkpick -n " << fish_quote(in_cmd)
          << (choices.values.empty() ? " -F" : " -x -a " + fish_quote(join(choices.values)))
          << " -d " << fish_quote(short_help(arg->get_description())) << "\n";
    }
  }
  return out.str();
}

void add_completion_command(CLI::App& app, int& exit_code) {
  auto shell = std::make_shared<Shell>(Shell::bash);
  CLI::App* cmd = app.add_subcommand(
      "completion", "Print the shell completion script of vkpick for bash, zsh or fish");
  add_enum_option(*cmd, "shell", *shell, kShells,
                  "bash (source it, or install it as share/bash-completion/completions/vkpick), "
                  "zsh (as _vkpick in $fpath) or fish (as vendor_completions.d/vkpick.fish)")
      ->required();
  cmd->callback([shell, &app, &exit_code] {
    exit_code = run_command([&] {
      switch (*shell) {
        case Shell::bash: std::cout << bash_completion(app); break;
        case Shell::zsh: std::cout << zsh_completion(app); break;
        case Shell::fish: std::cout << fish_completion(app); break;
      }
    });
  });
}

}  // namespace vkpick::cli
