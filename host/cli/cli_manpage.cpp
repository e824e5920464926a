#include "cli/cli_manpage.h"

#include <algorithm>
#include <cctype>
#include <iostream>
#include <sstream>

#include "cli/cli_common.h"
#include "cli/cli_definition.h"

namespace vkpick::cli {

namespace {

// Text for roff: backslashes escaped, and a line that would start with a control
// character ('.' or ') kept as text.
std::string roff(const std::string& text) {
  std::string out;
  bool line_start = true;
  for (char c : text) {
    if (line_start && (c == '.' || c == '\'')) out += "\\&";
    if (c == '\\') {
      out += "\\e";
    } else {
      out += c;
    }
    line_start = c == '\n';
  }
  return out;
}

// A command-line word in bold, its dashes as minus signs (so that it can be copied).
std::string bold_word(const std::string& word) {
  std::string out = "\\fB";
  for (char c : word) out += c == '-' ? std::string("\\-") : roff(std::string(1, c));
  return out + "\\fR";
}

std::string italic(const std::string& word) {
  return "\\fI" + roff(word) + "\\fR";
}

// The value an option takes, as the synopsis shows it: vulkan|cpu, LIST, TEXT...
std::string value_text(const CLI::Option& opt) {
  const Choices choices = option_choices(opt);
  if (choices.values.empty() || choices.list) {
    const std::string type = opt.get_type_name();
    return italic(type.substr(0, type.find(':')));
  }
  std::string out;
  for (const auto& v : choices.values) out += (out.empty() ? "" : "|") + italic(v);
  return out;
}

std::string option_heading(const CLI::Option& opt) {
  std::string out;
  for (const auto& name : option_names(opt)) out += (out.empty() ? "" : ", ") + bold_word(name);
  if (!is_flag(opt)) out += " " + value_text(opt);
  return out;
}

void write_options(std::ostream& out, CLI::App& cmd) {
  for (const CLI::Option* arg : positionals(cmd)) {
    out << ".TP\n"
        << italic(arg->get_name()) << (is_repeatable(*arg) ? " ..." : "") << "\n"
        << roff(arg->get_description()) << "\n";
  }
  for (const CLI::Option* opt : visible_options(cmd)) {
    out << ".TP\n" << option_heading(*opt) << "\n" << roff(opt->get_description());
    const Choices choices = option_choices(*opt);
    if (choices.list) {
      std::string values;
      for (const auto& v : choices.values) values += (values.empty() ? "" : ", ") + v;
      out << " (a comma-separated list of " << roff(values) << ")";
    }
    if (opt->get_required()) out << " (required)";
    if (!opt->get_default_str().empty()) out << " (default " << roff(opt->get_default_str()) << ")";
    out << "\n";
  }
}

// The one-line synopsis of a command: its required options, then [OPTIONS] and its
// positional arguments.
std::string synopsis(CLI::App& cmd) {
  std::string out = bold_word("vkpick") + " " + bold_word(cmd.get_name());
  bool optional = false;
  for (const CLI::Option* opt : visible_options(cmd)) {
    if (!opt->get_required()) {
      optional = true;
      continue;
    }
    out +=
        " " + bold_word(option_names(*opt).back()) + (is_flag(*opt) ? "" : " " + value_text(*opt));
  }
  if (optional) out += " [" + italic("OPTIONS") + "]";
  for (const CLI::Option* arg : positionals(cmd))
    out += " " + italic(arg->get_name()) + (is_repeatable(*arg) ? " ..." : "");
  return out;
}

}  // namespace

std::string manpage(CLI::App& app, const std::string& version) {
  std::ostringstream out;
  const auto commands = visible_commands(app);
  out << ".\\\" vkpick(1), generated from vkpick's command definitions by `vkpick manpage`.\n"
      << ".TH VKPICK 1 \"\" \"" << roff(version) << "\" \"User Commands\"\n"
      << ".nh\n.ad l\n"  // no hyphens, ragged right: option names and paths stay whole
      << ".SH NAME\nvkpick \\- headless GPU picking: the nearest triangle under each pixel of a "
         "moving camera\n"
      << ".SH SYNOPSIS\n"
      << bold_word("vkpick") << " " << italic("COMMAND") << " [" << italic("OPTIONS") << "]\n.br\n"
      << bold_word("vkpick") << " " << bold_word("--help") << "|" << bold_word("--version") << "\n"
      << ".br\n"
      << bold_word("vkpick") << " " << italic("COMMAND") << " " << bold_word("--help")
      << "\n.SH DESCRIPTION\n";
  std::istringstream description(app.get_description());
  for (std::string line; std::getline(description, line);) out << roff(line) << "\n.PP\n";
  out << "A mistyped command or option is named with the nearest known one. "
      << bold_word("vkpick completion") << " " << italic("SHELL")
      << " prints the shell completion script.\n.SH COMMANDS\n";
  for (CLI::App* cmd : commands)
    out << ".TP\n" << bold_word(cmd->get_name()) << "\n" << roff(cmd->get_description()) << "\n";
  for (CLI::App* cmd : commands) {
    std::string heading = "VKPICK " + cmd->get_name();
    std::transform(heading.begin(), heading.end(), heading.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    out << ".SH \"" << roff(heading) << "\"\n"
        << synopsis(*cmd) << "\n.PP\n"
        << roff(cmd->get_description()) << "\n";
    write_options(out, *cmd);
  }
  out << ".SH OPTIONS\n";
  write_options(out, app);
  out << ".SH \"EXIT STATUS\"\n"
      << ".TP\n"
      << kExitOk << "\nsuccess\n"
      << ".TP\n"
      << kExitRuntime << "\na runtime failure (no usable device, a failed write...)\n"
      << ".TP\n"
      << kExitInput << "\nbad input, named on stderr in one line (an unknown command "
      << "or option, a bad mesh, camera, pixel...)\n"
      << ".TP\n"
      << kExitDeviceGone << "\n"
      << bold_word("vkpick serve") << ": the device was lost and could not be made again\n"
      << ".SH \"SEE ALSO\"\n"
      << "The documents of the source tree: README.md; docs/conventions.md (cameras, pixels, rays, "
         "numbering, file formats), docs/frames.md ("
      << bold_word("vkpick frames") << "), docs/service.md (" << bold_word("vkpick serve")
      << "), docs/cli.md.\n";
  return out.str();
}

void add_manpage_command(CLI::App& app, int& exit_code, const std::string& version) {
  CLI::App* cmd = app.add_subcommand("manpage", "Print the manual page vkpick(1) (roff)");
  cmd->group("");  // hidden: the build writes the page
  cmd->callback([&app, &exit_code, version] {
    exit_code = run_command([&] { std::cout << manpage(app, version); });
  });
}

}  // namespace vkpick::cli
