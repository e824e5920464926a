#include "cli/cli_definition.h"

namespace vkpick::cli {

namespace {

// The type name of add_choice_list_option's options: --help shows LIST:{a,b,...}.
constexpr const char* kChoiceListType = "LIST";

}  // namespace

std::vector<CLI::App*> visible_commands(CLI::App& app) {
  return app.get_subcommands([](CLI::App* cmd) { return !cmd->get_group().empty(); });
}

std::vector<CLI::Option*> visible_options(CLI::App& cmd) {
  return cmd.get_options(
      [](CLI::Option* opt) { return opt->nonpositional() && !opt->get_group().empty(); });
}

std::vector<CLI::Option*> positionals(CLI::App& cmd) {
  return cmd.get_options(
      [](CLI::Option* opt) { return !opt->nonpositional() && !opt->get_group().empty(); });
}

std::vector<std::string> option_names(const CLI::Option& opt) {
  std::vector<std::string> names;
  for (const auto& s : opt.get_snames()) names.push_back("-" + s);
  for (const auto& l : opt.get_lnames()) names.push_back("--" + l);
  return names;
}

bool is_flag(const CLI::Option& opt) {
  return opt.get_expected_max() == 0;
}

bool is_repeatable(const CLI::Option& opt) {
  return !is_flag(opt) && opt.get_expected_max() > 1;
}

Choices option_choices(const CLI::Option& opt) {
  // get_type_name() is the type and each validator's description, ':'-separated, as --help
  // shows them: "TEXT:{vulkan,cpu}".
  const std::string type = opt.get_type_name();
  Choices choices;
  const auto open = type.find(":{");
  if (open == std::string::npos) return choices;
  const auto close = type.find('}', open);
  if (close == std::string::npos) return choices;
  const std::string set = type.substr(open + 2, close - open - 2);
  std::size_t start = 0;
  while (start <= set.size()) {
    const std::size_t comma = std::min(set.find(',', start), set.size());
    if (comma > start) choices.values.push_back(set.substr(start, comma - start));
    start = comma + 1;
  }
  choices.list = type.compare(0, open, kChoiceListType) == 0;
  return choices;
}

CLI::Option* add_choice_list_option(CLI::App& cmd, const std::string& flag, std::string& target,
                                    const std::vector<std::string>& values,
                                    const std::string& help) {
  std::string set = "{";
  for (std::size_t i = 0; i < values.size(); ++i) set += (i ? "," : "") + values[i];
  set += "}";
  // Describes the values only: it accepts every input, which the command checks.
  CLI::Validator describe([](std::string&) { return std::string(); }, set);
  return cmd.add_option(flag, target, help)->check(describe)->type_name(kChoiceListType);
}

bool may_name_file(const CLI::Option& opt) {
  const std::string type = opt.get_type_name();
  return !is_flag(opt) && option_choices(opt).values.empty() &&
         type.substr(0, type.find(':')) == "TEXT";
}

std::string short_help(const std::string& help, std::size_t max_chars) {
  std::size_t end = 0;
  int depth = 0;  // of parentheses: a stop inside them does not end the text
  for (; end < help.size(); ++end) {
    const char c = help[end];
    depth += c == '(' ? 1 : c == ')' ? -1 : 0;
    if (c == '\n' ||
        (depth == 0 && (c == ';' || c == ':') && end + 1 < help.size() && help[end + 1] == ' '))
      break;
  }
  std::string text = help.substr(0, end);
  if (text.size() > max_chars) {
    const auto space = text.rfind(' ', max_chars - 3);
    text = text.substr(0, space == std::string::npos ? max_chars - 3 : space) + "...";
  }
  return text;
}

}  // namespace vkpick::cli
