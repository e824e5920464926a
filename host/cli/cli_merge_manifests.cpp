// `vkpick merge-manifests`: joins the frames.json files of the shards of one animation
// (`vkpick frames --shard K/N`, each into its own folder) into one manifest whose file
// names are relative to where it is written.
#include <iostream>

#include "base/errors.h"
#include "cli/cli_commands.h"
#include "cli/cli_common.h"
#include "frames/frames_manifest.h"

namespace vkpick::cli {

namespace {

struct MergeOptions {
  std::vector<std::string> inputs;
  std::string out;
  bool allow_partial = false;
  bool quiet = false;
};

std::string list_frames(const std::vector<std::uint64_t>& ks) {
  std::string s;
  const std::size_t shown = std::min<std::size_t>(ks.size(), 10);
  for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + std::to_string(ks[i]);
  if (ks.size() > shown) s += ", ...";
  return s;
}

void run_merge(const MergeOptions& opts) {
  MergeResult merged = merge_manifests(opts.inputs, opts.out);
  if (!merged.missing.empty() && !opts.allow_partial)
    throw InputError(std::to_string(merged.missing.size()) + " of the animation's " +
                     std::to_string(merged.animation_frames) + " frames are in no manifest (" +
                     list_frames(merged.missing) + "); render them, or pass --allow-partial");
  try {
    merged.manifest.write(opts.out);
  } catch (const RuntimeFailure& e) {
    throw InputError(std::string("cannot write --out: ") + e.what());
  }
  if (!opts.quiet)
    std::cerr << "vkpick: merged " << merged.manifest.frames().size() << " frames from "
              << opts.inputs.size() << " manifests into " << opts.out
              << (merged.missing.empty()
                      ? std::string()
                      : " (" + std::to_string(merged.missing.size()) + " frames missing)")
              << "\n";
}

}  // namespace

void add_merge_manifests_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<MergeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "merge-manifests", "Join the frames.json files of the shards of one animation into one");
  cmd->add_option("manifests", opts->inputs, "The shards' frames.json files")->required();
  cmd->add_option("--out", opts->out, "The merged manifest (written atomically)")->required();
  cmd->add_flag("--allow-partial", opts->allow_partial,
                "Accept manifests that together lack some frames of the animation");
  cmd->add_flag("--quiet", opts->quiet, "No summary on stderr");
  cmd->callback([opts, &exit_code] { exit_code = run_command([&] { run_merge(*opts); }); });
}

}  // namespace vkpick::cli
