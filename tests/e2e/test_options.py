"""Options and paths users reach that no other test does: --accel brute on frames and serve,
--max-batch-rays, merge-manifests given a malformed or missing manifest, --device given
a device that is not there, --resume over a damaged NPY, and scripts/demo itself."""
import json
import os
import pathlib
import subprocess

import pytest

from serve_support import StdioServer

SMALL_ROOM = {"o0": [0, 1.2, 5], "o1": [2, 1, 4], "a0": [0, 0.8, 0], "a1": [0.2, 0.8, 0],
              "duration": 1, "width": 48, "height": 36, "fovy_deg": 55, "near": 0.1, "far": 100}
ROOT = pathlib.Path(__file__).resolve().parents[2]


def folder_bytes(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.name != "frames.json"}


def test_frames_brute_force_writes_the_same_files_as_the_bvh(vk, write, tmp_path):
    cam = write("cam.json", SMALL_ROOM)
    outs = {}
    for accel in ("bvh", "brute"):
        out = tmp_path / accel
        r = vk("frames", "--mesh", "builtin:room", "--camera", cam, "--fps", "2", "--out", out,
               "--images", "ids,depth", "--accel", accel, "--quiet")
        assert r.code == 0, r.err
        outs[accel] = folder_bytes(out)
    assert len(outs["bvh"]) == 9  # 3 frames: NPY, ids and depth pictures
    assert outs["bvh"] == outs["brute"]


def test_serve_brute_force_answers_as_the_bvh(write):
    pixels = [[x, y] for x in range(0, 640, 37) for y in range(0, 480, 41)]
    answers = {}
    for accel in ("bvh", "brute"):
        with StdioServer(["--mesh", "builtin:room", "--accel", accel]) as s:
            answers[accel] = s.request({"id": 1, "op": "pick", "time": 0.5, "pixels": pixels})
            assert s.close() == 0
    assert "hits" in answers["bvh"] and len(answers["bvh"]["hits"]) == len(pixels)
    assert sum(h["hit"] for h in answers["bvh"]["hits"]) > len(pixels) // 2
    assert answers["bvh"] == answers["brute"]


def test_max_batch_rays_bounds_a_batch_without_changing_answers():
    """Requests sent together batch up to --max-batch-rays rays (never below --max-rays, so
    one request always fits): with both at 100, eight picks of 60 pixels each cannot share
    a dispatch, and every answer is unchanged."""
    requests = [{"id": i, "op": "pick", "time": 0.25,
                 "pixels": [[(i * 53 + 7 * k) % 640, (i * 29 + 11 * k) % 480] for k in range(60)]}
                for i in range(8)]
    replies = {}
    for bound in ("262144", "100"):
        with StdioServer(["--mesh", "builtin:room", "--max-batch-rays", bound, "--max-rays", "100",
                          "--batch-window-us", "20000"]) as s:
            for r in requests:
                s.send(r)
            got = sorted((s.receive() for _ in requests), key=lambda r: r["id"])
            info = s.request({"op": "info"})
            assert s.close() == 0
        replies[bound] = (got, info["counters"])
    assert replies["100"][0] == replies["262144"][0]
    assert all("hits" in r for r in replies["100"][0])
    # 60 rays each: no batch under a 100-ray bound holds two requests.
    assert replies["100"][1]["largest_batch"] == 1, replies["100"][1]


@pytest.mark.parametrize("body,words", [
    ("{bad", ["a.json", "not a vkpick frames manifest", "invalid JSON"]),
    ('{"frames": 3}', ["a.json"]),
    (None, ["cannot read", "a.json"]),
])
def test_merge_manifests_refuses_a_malformed_or_missing_manifest(vk, tmp_path, body, words):
    src = tmp_path / "a.json"
    if body is not None:
        src.write_text(body)
    out = tmp_path / "merged.json"
    r = vk("merge-manifests", "--out", out, src)
    assert r.code == 2, (r.code, r.err)
    for w in words:
        assert w in r.err, r.err
    assert not out.exists()


@pytest.mark.parametrize("device,words", [
    ("99", ["device index 99 is out of range"]),
    ("no-such-gpu", ['no device name contains "no-such-gpu"']),
])
def test_a_missing_device_is_a_runtime_failure_naming_it(vk, device, words):
    r = vk("pick", "--mesh", "builtin:tri", "--pixel", "1,1", "--device", device)
    assert r.code == 1, (r.code, r.err)
    for w in words:
        assert w in r.err, r.err
    assert r.out == ""


def test_demo_picks_the_builtin_room(tmp_path):
    """scripts/demo as the README gives it: installs what is missing (nothing, here), builds
    (up to date), installs vkpick (here into VKPICK_PREFIX, a temporary folder, instead of
    /usr/local), picks three pixels of builtin:room, in text and as JSON, and the centre of a
    mesh file given without a camera. It uses the main build (VKPICK_BUILD_DIR, else build/),
    also when the suite runs a sanitized binary."""
    build = pathlib.Path(os.environ.get("VKPICK_BUILD_DIR", ROOT / "build"))
    prefix = tmp_path / "prefix"
    env = dict(os.environ, VKPICK_BUILD_DIR=str(build), VKPICK_PREFIX=str(prefix))
    proc = subprocess.run([ROOT / "scripts/demo"], capture_output=True, text=True, env=env,
                          timeout=600, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "validation:" not in proc.stderr
    installed = prefix / "bin/vkpick"
    assert f"demo: installed {installed}" in proc.stdout
    assert installed.read_bytes() == (build / "host/vkpick").read_bytes()
    version = subprocess.run([installed, "--version"], capture_output=True, text=True, timeout=60)
    assert version.returncode == 0 and version.stdout.startswith("vkpick ")
    lines = proc.stdout.splitlines()
    json_line = lines[lines.index("$ vkpick pick --mesh builtin:room --pixel 320,240") + 1]
    pick = json.loads(json_line)
    same = subprocess.run([build / "host/vkpick", "pick", "--mesh", "builtin:room", "--pixel", "320,240"],
                          capture_output=True, text=True, timeout=300)
    assert pick == json.loads(same.stdout)
    assert pick["hit"] and pick["object"]["name"] == "sphere"
    assert proc.stdout.count("vkpick pick --mesh builtin:room") == 2
    # The mesh without a camera: a hit at the centre, the default camera named on stderr,
    # and printed as a camera file.
    cube = lines[lines.index("$ vkpick pick --mesh cube.obj --pixel 320,240 --format text") + 1]
    assert "(320, 240)" in cube and "triangle" in cube, proc.stdout
    assert "no --camera: using the default camera" in proc.stderr
    camera = json.loads(lines[-1])
    assert camera["eye"] == [0.0, 0.0, 3.4641016] and camera["width"] == 640


@pytest.mark.parametrize("damage", ["truncated", "bad magic"])
def test_resume_renders_a_damaged_npy_again(vk, write, tmp_path, damage):
    """--resume keeps only frames whose NPY is complete: a truncated file or one with a
    damaged header is cast again, byte-identical to the first run's."""
    cam = write("cam.json", SMALL_ROOM)
    out = tmp_path / "out"
    args = ("frames", "--mesh", "builtin:room", "--camera", cam, "--fps", "3", "--out", out, "--quiet")
    assert vk(*args).code == 0
    good = (out / "frame_00002.npy").read_bytes()
    data = good[:100] if damage == "truncated" else b"XXXXXX" + good[6:]
    (out / "frame_00002.npy").write_bytes(data)
    r = vk(*args, "--resume")
    assert r.code == 0, r.err
    assert (out / "frame_00002.npy").read_bytes() == good
    run = json.loads((out / "frames.json").read_text())["run"]
    assert run["frames_rendered"] == 1 and run["frames_skipped"] == 3, run
