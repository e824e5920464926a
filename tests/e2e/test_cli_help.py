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


def manifest(folder):
    return json.loads((pathlib.Path(folder) / "frames.json").read_text())


def test_frames_without_fps_runs_at_30(vk, write, tmp_path):
    cam = write("cam.json", ROOM_CAMERA)
    base = ["frames", "--mesh", "builtin:room", "--camera", cam, "--quiet"]
    # A 2 s camera at 30 frames/s has the frames 0 .. 60; frame 60 is at tau = 2.
    r = vk(*base, "--out", tmp_path / "default", "--frames", "59:")
    assert r.code == 0, r.err
    m = manifest(tmp_path / "default")
    assert m["fps"] == 30
    assert [(f["k"], f["tau"]) for f in m["frames"]] == [(59, 59 / 30), (60, 2.0)]
    past = vk(*base, "--out", tmp_path / "past", "--frames", "61:")
    assert past.code == 2 and "--frames" in past.err, past.err
    # The default is --fps 30 given: the same files, byte for byte.
    given = vk(*base, "--out", tmp_path / "given", "--frames", "59:", "--fps", "30")
    assert given.code == 0, given.err
    for name in ("frame_00059.npy", "frame_00060.npy"):
        assert (tmp_path / "default" / name).read_bytes() == (tmp_path / "given" / name).read_bytes()
    strip = lambda m: {**{k: v for k, v in m.items() if k not in ("run", "frames")},  # noqa: E731
                       "frames": [{k: v for k, v in f.items() if k not in ("ms", "ms_parts")}
                                  for f in m["frames"]]}
    assert strip(manifest(tmp_path / "given")) == strip(m)
    h = vk("frames", "--help")
    assert "Frames per second (default 30)" in h.out


def test_frames_of_a_gltf_animation_without_fps(vk, tmp_path):
    # builtin:orbit is an animated glTF scene with its own moving camera: 30 frames/s too.
    info = vk("info", "--mesh", "builtin:orbit", "--format", "camera")
    assert info.code == 0, info.err
    duration = json.loads(info.out)["duration"]
    last = int(duration * 30)  # floor(duration * fps)
    r = vk("frames", "--mesh", "builtin:orbit", "--out", tmp_path / "o", "--frames", f"{last}:",
           "--quiet")
    assert r.code == 0, r.err
    m = manifest(tmp_path / "o")
    assert m["fps"] == 30 and [f["k"] for f in m["frames"]] == [last]
    assert m["frames"][0]["tau"] == last / 30


def bash_complete(script, *words):
    """COMPREPLY of the completion function for the command line `words`, the last of them
    the word being completed."""
    code = ('source "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); _vkpick; '
            'printf "%s\\n" "${COMPREPLY[@]}"')
    p = subprocess.run(["bash", "-c", code, "bash", str(script), *words], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0 and p.stderr == "", p.stderr
    return [w for w in p.stdout.splitlines() if w]


@pytest.fixture(scope="module")
def bash_script(tmp_path_factory):
    r = subprocess.run([VKPICK, "completion", "bash"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    path = tmp_path_factory.mktemp("completion") / "vkpick.bash"
    path.write_text(r.stdout)
    return path


def test_bash_completion(bash_script):
    p = subprocess.run(["bash", "-n", str(bash_script)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "complete -o default -F _vkpick vkpick" in bash_script.read_text()
    assert bash_complete(bash_script, "vkpick", "pi") == ["pick"]
    assert bash_complete(bash_script, "vkpick", "") == COMMANDS
    assert bash_complete(bash_script, "vkpick", "pick", "--backend", "") == ["vulkan", "cpu"]
    assert bash_complete(bash_script, "vkpick", "pick", "--backend", "=", "c") == ["cpu"]
    assert bash_complete(bash_script, "vkpick", "cast", "--accel", "") == ["bvh", "brute"]
    assert bash_complete(bash_script, "vkpick", "pick", "--query", "") == ["nearest", "any"]
    assert bash_complete(bash_script, "vkpick", "info", "--format", "") == ["json", "text", "camera"]
    assert bash_complete(bash_script, "vkpick", "frames", "--images", "ids,d") == ["ids,depth"]
    assert bash_complete(bash_script, "vkpick", "frames", "--images", "") == [
        "ids", "objects", "depth", "shaded", "all"]
    assert bash_complete(bash_script, "vkpick", "frames", "--qu") == ["--quiet"]
    assert bash_complete(bash_script, "vkpick", "completion", "") == ["bash", "zsh", "fish"]
    assert bash_complete(bash_script, "vkpick", "pick", "--mesh", "") == []  # file names: bash's own


def test_bash_completion_offers_every_option_of_every_command(vk, bash_script):
    for cmd in COMMANDS:
        h = vk(cmd, "--help")
        assert h.code == 0, h.err
        # The long options its help lists (the first word of each option line: "-h,--help").
        listed = {name for line in h.out.splitlines() if line.startswith("  ")
                  and line.strip().startswith("-") for name in line.split()[0].split(",")
                  if name.startswith("--")}
        offered = set(bash_complete(bash_script, "vkpick", cmd, "--"))
        assert listed and listed <= offered, (cmd, listed - offered)


@pytest.mark.parametrize("shell", ["zsh", "fish"])
def test_zsh_and_fish_completions(vk, tmp_path, shell):
    r = vk("completion", shell)
    assert r.code == 0, r.err
    text = r.out
    for cmd in COMMANDS:
        assert (f"'{cmd}:" in text) if shell == "zsh" else (f" -a {cmd} -d " in text), cmd
    if shell == "zsh":
        assert text.startswith("#compdef vkpick\n")
        assert "'--backend=[vulkan (default) or cpu (the reference caster)]:TEXT:(vulkan cpu)'" in text
        assert "_values -s , LIST ids objects depth shaded all" in text
    else:
        assert "-l backend -x -a 'vulkan cpu'" in text
        assert "string split , ids,objects,depth,shaded,all" in text
    if shutil.which(shell):
        path = tmp_path / f"vkpick.{shell}"
        path.write_text(text)
        p = subprocess.run([shell, "-n", str(path)], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr


def test_completion_refuses_an_unknown_shell(vk):
    r = vk("completion", "tcsh")
    assert r.code == 2 and "tcsh not in {bash,zsh,fish}" in r.err, r.err


def test_built_files_are_the_commands_output(vk):
    for name, args in [("vkpick.1", ["manpage"]), ("vkpick.bash", ["completion", "bash"]),
                       ("vkpick.zsh", ["completion", "zsh"]), ("vkpick.fish", ["completion", "fish"])]:
        built = BUILD_HOST / name
        assert built.is_file(), f"{built} was not built"
        r = vk(*args)
        assert r.code == 0, r.err
        assert built.read_text() == r.out, name


def render_man(*args, env=None):
    if shutil.which("man") is None:
        if IN_CI:
            pytest.fail("man is not installed (scripts/setup installs man-db)")
        pytest.skip("man is not installed (scripts/setup installs man-db)")
    full_env = dict(os.environ, MANWIDTH="100", MANPAGER="cat", PAGER="cat", **(env or {}))
    p = subprocess.run(["man", *args], capture_output=True, text=True, env=full_env, timeout=60)
    assert p.returncode == 0, p.stderr
    return p


def test_manual_page_renders_every_command(vk):
    page = BUILD_HOST / "vkpick.1"
    p = render_man("--warnings", "-l", str(page))
    assert p.stderr == "", p.stderr  # no roff warnings
    text = p.stdout
    headings = [line for line in text.splitlines() if line and not line[0].isspace()]
    assert headings[0].startswith("VKPICK(1)")
    for section in ["NAME", "SYNOPSIS", "DESCRIPTION", "COMMANDS", "OPTIONS", "EXIT STATUS", "SEE ALSO"]:
        assert section in headings, section
    assert [h for h in headings if h.startswith("VKPICK ")] == ["VKPICK " + c.upper() for c in COMMANDS]
    commands = text.split("\nCOMMANDS\n")[1].split("\nVKPICK PICK\n")[0]
    named = [line.split()[0] for line in commands.splitlines()
             if line.startswith(" " * 7) and not line.startswith(" " * 8)]
    assert named == COMMANDS
    pick = text.split("\nVKPICK PICK\n")[1].split("\nVKPICK SELECT\n")[0]
    assert "vkpick pick --mesh TEXT --pixel TEXT [OPTIONS]" in pick
    assert "--backend vulkan|cpu" in pick and "--query nearest|any" in pick
    frames = text.split("\nVKPICK FRAMES\n")[1]
    assert "--images LIST" in frames and "Frames per second (default 30)" in frames


def test_installed_manual_page_and_completion(tmp_path):
    build = BUILD_HOST.parent
    if not (build / "cmake_install.cmake").is_file():
        if IN_CI:
            pytest.fail(f"{build} is not a build folder")
        pytest.skip(f"{VKPICK} is not in a build folder")
    p = subprocess.run(["cmake", "--install", str(build), "--prefix", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    completion = tmp_path / "share/bash-completion/completions/vkpick"
    assert bash_complete(completion, "vkpick", "pi") == ["pick"]
    assert (tmp_path / "share/zsh/site-functions/_vkpick").is_file()
    assert (tmp_path / "share/fish/vendor_completions.d/vkpick.fish").is_file()
    man = render_man("vkpick", env={"MANPATH": str(tmp_path / "share/man")})
    assert "VKPICK MERGE-MANIFESTS" in man.stdout
