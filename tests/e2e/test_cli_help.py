"""The command line's first minute (docs/cli.md): a mistyped command or option named with the
nearest known one, `vkpick` alone printing the usage, `frames` without --fps, the shell
completions (run under bash's compgen) and the manual page (rendered by man)."""
import json
import os
import pathlib
import shutil
import subprocess

import pytest

from conftest import IN_CI, VKPICK

# Every command `vkpick --help` lists, written out here as the truth the generated usage,
# completions and manual page are held to.
COMMANDS = ["pick", "select", "devices", "serve", "cast", "frames", "merge-manifests", "info",
            "completion"]
BUILD_HOST = pathlib.Path(VKPICK).resolve().parent  # the build writes the page and scripts here
ROOM_CAMERA = {"o0": [-2.5, 1.6, 4], "o1": [2.5, 1.6, 4], "a0": [0, 0.9, -1], "a1": [0.5, 0.7, -1],
               "duration": 2, "up": [0, 1, 0], "width": 16, "height": 12, "fovy_deg": 60,
               "near": 0.05, "far": 50}


def first_line(text):
    return text.splitlines()[0] if text else ""


@pytest.mark.parametrize("args, message", [
    (["pik", "--mesh", "builtin:room", "--pixel", "1,1"],
     "vkpick: error: unknown command 'pik'; did you mean 'pick'?"),
    (["frmaes", "--mesh", "builtin:room"], "vkpick: error: unknown command 'frmaes'; did you mean 'frames'?"),
    (["merge", "--out", "x.json"],  # a prefix of one command only
     "vkpick: error: unknown command 'merge'; did you mean 'merge-manifests'?"),
    (["pik", "pick", "--mesh", "builtin:room", "--pixel", "1,1"],  # the typo before the command
     "vkpick: error: unknown command 'pik'; did you mean 'pick'?"),
    (["pick", "--mesh", "builtin:room", "--pixle", "1,1"],
     "vkpick: error: unknown option '--pixle'; did you mean '--pixel'?"),
    (["pick", "--pixle", "1,1"],  # named although --mesh and --pixel are missing too
     "vkpick: error: unknown option '--pixle'; did you mean '--pixel'?"),
    (["frames", "--mesh", "builtin:room", "--out", "o", "--imgaes=ids"],
     "vkpick: error: unknown option '--imgaes'; did you mean '--images'?"),
    (["--verison"], "vkpick: error: unknown option '--verison'; did you mean '--version'?"),
])
def test_typo_names_the_nearest(vk, tmp_path, args, message):
    r = vk(*args)
    assert r.code == 2, r.err
    assert first_line(r.err) == message, r.err
    assert r.out == ""


def test_far_words_get_no_suggestion(vk):
    r = vk("xyzzy", "--mesh", "builtin:room")
    assert r.code == 2
    assert first_line(r.err).startswith("vkpick: error: unknown command 'xyzzy'; the commands: "), r.err
    assert "did you mean" not in r.err
    listed = first_line(r.err).split("the commands: ")[1].split(" (")[0].split(", ")
    assert listed == COMMANDS
    r = vk("pick", "--mesh", "builtin:room", "--pixel", "1,1", "--zzzz")
    assert r.code == 2
    assert first_line(r.err) == "vkpick: error: unknown option '--zzzz' (vkpick pick --help lists its options)"
    r = vk("--mesh", "builtin:room")  # an option of the commands, before any command
    assert r.code == 2
    assert first_line(r.err).startswith("vkpick: error: unknown option '--mesh'; a command's options "
                                        "follow it (vkpick COMMAND --mesh ...)"), r.err


def test_other_usage_errors_keep_their_words(vk):
    # A value left over is not an unknown word: CLI11's own message stays.
    r = vk("pick", "--mesh", "builtin:room", "--pixel", "1,1", "2,2")
    assert r.code == 2
    assert first_line(r.err) == "The following argument was not expected: 2,2"
    r = vk("pick")
    assert (r.code, first_line(r.err)) == (2, "--mesh is required")


def subcommands_listed(help_text):
    section = help_text.split("Subcommands:\n")[1]
    return [line.split()[0] for line in section.splitlines() if line.startswith("  ") and line.strip()]


def test_bare_command_prints_the_usage(vk):
    r = vk()
    assert r.code == 2
    assert r.out == ""
    assert "Usage: " in r.err and "SUBCOMMAND" in r.err, r.err
    assert subcommands_listed(r.err) == COMMANDS  # every command, the hidden `manpage` not
    h = vk("--help")
    assert h.code == 0 and subcommands_listed(h.out) == COMMANDS
