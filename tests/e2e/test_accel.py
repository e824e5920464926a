"""`--accel bvh|brute` end to end: both searches give the same answer, pixel for pixel."""
import os
import pathlib

import pytest

from conftest import STATIC_CAMERA


def pixels(width, height, step):
    out = []
    for y in range(0, height, step):
        for x in range((y * 7) % step, width, step):
            out += ["--pixel", f"{x},{y}"]
    return out


def pick(vk, accel, *args):
    r = vk("pick", "--accel", accel, *args)
    assert r.code == 0, r.err
    return r.json_lines()


@pytest.mark.parametrize("mesh", ["builtin:room", "builtin:spheres?n=300", "builtin:tri"])
def test_bvh_and_brute_agree_on_builtin_scenes(vk, mesh):
    # The builtin cameras are 640x480 (tri: 160x120): a sparse grid over the whole view.
    size, step = ((160, 120), 7) if mesh == "builtin:tri" else ((640, 480), 23)
    px = pixels(*size, step)
    bvh = pick(vk, "bvh", "--mesh", mesh, *px)
    brute = pick(vk, "brute", "--mesh", mesh, *px)
    assert bvh == brute
    assert sum(p["hit"] for p in bvh) > 10


def test_bvh_is_the_default(vk):
    px = pixels(640, 480, 41)
    assert pick(vk, "bvh", "--mesh", "builtin:room", *px) == \
        vk("pick", "--mesh", "builtin:room", *px).json_lines()


def test_bvh_and_brute_agree_on_a_shared_mesh(vk, write):
    shared = os.environ.get("VKPICK_SHARED_MESHES", "")
    bunny = pathlib.Path(shared) / "stanford-bunny.obj"
    if not bunny.is_file():
        pytest.skip("../shared/meshes/stanford-bunny.obj is absent: shared-mesh check skipped")
    cam = write("cam.json", dict(STATIC_CAMERA, eye=[-0.02, 0.11, 0.25], at=[-0.02, 0.11, 0.0],
                                 width=64, height=48,
                                 frustum={"l": -0.008, "r": 0.008, "b": -0.006, "t": 0.006,
                                          "n": 0.01, "f": 10}))
    px = pixels(64, 48, 3)
    bvh = pick(vk, "bvh", "--mesh", bunny, "--camera", cam, *px)
    assert bvh == pick(vk, "brute", "--mesh", bunny, "--camera", cam, *px)
    assert sum(p["hit"] for p in bvh) > 30


def test_unknown_accel_is_bad_input(vk):
    r = vk("pick", "--mesh", "builtin:tri", "--accel", "kd-tree", "--pixel", "1,1")
    assert r.code == 2
    assert "--accel" in r.err and "kd-tree" in r.err


def test_every_scene_command_offers_accel(vk):
    # Every command that casts against a scene (it has --backend) takes --accel too.
    top = vk("--help").out
    commands = [c for c in ("pick", "select", "frames", "cast", "serve", "info") if f" {c}" in top]
    assert "pick" in commands
    for c in commands:
        h = vk(c, "--help").out
        if "--backend" in h:
            assert "--accel" in h, c


def test_frames_through_the_tile_bins_and_the_traversal_are_the_same_bytes(vk, tmp_path):
    # The room's frames: auto takes the bins for them (short lists), never the traversal.
    out = {}
    for mode in ["always", "never", "auto"]:
        r = vk("frames", "--mesh", "builtin:room", "--fps", "2", "--out", tmp_path / mode,
               "--quiet", env={"VKPICK_TILES": mode})
        assert r.code == 0, r.err
        out[mode] = sorted((p.name, p.read_bytes()) for p in (tmp_path / mode).glob("*.npy"))
    assert len(out["never"]) > 3
    assert out["always"] == out["never"] == out["auto"]


def test_a_bad_tiles_mode_is_refused_with_its_name(vk):
    r = vk("pick", "--mesh", "builtin:tri", "--pixel", "1,1", env={"VKPICK_TILES": "sometimes"})
    assert r.code == 1
    assert 'VKPICK_TILES is "sometimes"' in r.err and "auto, always or never" in r.err
