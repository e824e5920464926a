"""Every animation of a file together (docs/conventions.md, "Animated glTF", "Which
animation"): `--animation all`, and the default, which is all where no two animations
target the same node property, else the first with one line on stderr. Checked against
answers worked out by hand (rays cast at chosen times onto a sliding triangle and a
spinning bar, each moved by its own animation, of its own length), the float64 sampler of
test_animation.py (every channel of every animation sampled at the one time) and the file
flattened by hand at each frame; and the refusal of `all` where two animations target the
same property, `info` and `frames.json`."""
import json
import math

import numpy as np
import pytest

from npy_support import load_hits
from test_animation import INSTANCING_VARIANT, Doc, expect_input_error, flattened, spec_world_matrices, zrot

TRI_POS = [[-1, -1, 0], [1, -1, 0], [0, 1, 0]]
# A bar along +x from its node's origin: triangle A (0, 1, 2) below its diagonal from
# (0, -0.25) to (2, 0.25), triangle B (0, 2, 3) above.
BAR_POS = [[0, -0.25, 0], [2, -0.25, 0], [2, 0.25, 0], [0, 0.25, 0]]
SLIDE = (0, "translation", "LINEAR", [0.0, 2.0], [[-3, 0, -5], [3, 0, -5]])
SPIN = (1, "rotation", "LINEAR", [0.0, 1.0], [zrot(0), zrot(90)])
# What the second animation of the conflicting file does: it too moves the slider.
SHOVE = (0, "translation", "STEP", [0.0], [[0, 2, -5]])
CAMERA = {"eye": [0, 1.5, 10], "at": [0, 1.5, -5], "width": 40, "height": 32, "fovy_deg": 50, "near": 0.1,
          "far": 100}
FPS = 2


def two_animations_doc(conflict=False):
    """Node 0 "slider" (a triangle at z = -5, rest x = 0) moved by "slide" over 2 s; node 1
    "spinner" (the bar at (0, 3, -4), rest along +x) turned about z by "spin" from 0 to 90
    degrees over 1 s. With `conflict`, the second animation "shake" turns the spinner and
    also moves the slider."""
    d = Doc()
    tri = d.mesh("tri", TRI_POS, [0, 1, 2])
    bar = d.mesh("bar", BAR_POS, [0, 1, 2, 0, 2, 3])
    slider = d.node(name="slider", mesh=tri, translation=[0, 0, -5])
    spinner = d.node(name="spinner", mesh=bar, translation=[0, 3, -4])
    d.gltf["scenes"][0]["nodes"] = [slider, spinner]
    d.animation("slide", [SLIDE])
    d.animation("shake" if conflict else "spin", [SPIN, SHOVE] if conflict else [SPIN])
    return d


@pytest.fixture
def scene(tmp_path):
    def make(conflict=False):
        path = tmp_path / ("conflict.gltf" if conflict else "two.gltf")
        path.write_text(json.dumps(two_animations_doc(conflict).json()))
        return path
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(CAMERA))
    return make, cam


# Rays straight down -z from (x, y, 10): the slider's triangle is hit at t = 15, the bar at
# t = 14 (prims 1 and 2). Each answer is worked out by hand: the slider at tau is at
# x = -3 + 3 tau (held at 3 after 2 s), its triangle spanning x in [-0.5, 0.5] about it at
# y = 0; the bar at 45 degrees at tau = 0.5, at 90 degrees from 1 s on (its last key held).
RAYS = [(1.5, 0.0), (-1.5, 0.0), (0.0, 0.0), (0.5, 3.5), (0.1, 4.2), (1.5, 3.1)]
MISS = None
BOTH = {  # --animation all, and the default of the file without a conflict
    0.5: [MISS, (15, 0), MISS, (14, 2), MISS, MISS],  # slider at -1.5; (0.5, 3.5) on B at 45
    1.5: [(15, 0), MISS, MISS, MISS, (14, 1), MISS],  # slider at 1.5; (0.1, 4.2) on A at 90
    3.0: [MISS, MISS, MISS, MISS, (14, 1), MISS],  # slider held at 3; bar held at 90
}
ONLY = {  # one animation at tau 1.5: "slide" (the bar at rest) or "spin" (the slider at rest)
    "0": [(15, 0), MISS, MISS, MISS, MISS, (14, 1)],
    "1": [MISS, MISS, (15, 0), MISS, (14, 1), MISS],
}


def cast(vk, tmp_path, mesh, tau, *extra):
    rays = np.array([[x, y, 10, 0, 0, -1] for x, y in RAYS], dtype="<f4")
    rays_path = tmp_path / "rays.npy"
    np.save(rays_path, rays)
    out = tmp_path / "hits.npy"
    r = vk("cast", "--mesh", mesh, "--rays", rays_path, "--out", out, "--quiet", "--time", repr(tau), *extra)
    assert r.code == 0, r.err
    _, hits = load_hits(out)
    return [MISS if prim < 0 else (t, prim) for t, prim, _, _ in hits], r.err


def assert_hits(got, want, what):
    assert len(got) == len(want), what
    for i, (g, w) in enumerate(zip(got, want)):
        if w is MISS:
            assert g is MISS, (what, RAYS[i], g)
        else:
            assert g is not MISS and g[1] == w[1] and math.isclose(g[0], w[0], rel_tol=1e-6), (what, RAYS[i], g, w)


@pytest.mark.parametrize("backend", [(), ("--accel", "brute"), ("--backend", "cpu")][:1 if INSTANCING_VARIANT else 3],
                         ids=["bvh", "brute", "cpu"][:1 if INSTANCING_VARIANT else 3])
def test_all_and_the_default_play_both_by_hand(vk, scene, tmp_path, backend):
    make, _ = scene
    path = make()
    for tau, want in BOTH.items():
        for choice in ([], ["--animation", "all"]):
            got, err = cast(vk, tmp_path, path, tau, *choice, *backend)
            assert_hits(got, want, (tau, choice))
            assert err == ""  # no conflict: nothing to say
    for choice, want in ONLY.items():
        got, _ = cast(vk, tmp_path, path, 1.5, "--animation", choice, *backend)
        assert_hits(got, want, choice)


def test_frames_follow_the_specification_and_the_flattened_file(vk, scene, tmp_path):
    make, cam = scene
    path = make()
    doc = two_animations_doc()
    out = tmp_path / "all"
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", out, "--quiet", "--backend", "cpu")
    assert r.code == 0 and r.err == "", r.err
    m = json.loads((out / "frames.json").read_text())
    # The longer animation sets the frames: 0 .. 2 s at 2 fps.
    assert m["animation"] == {"index": "all", "name": None, "duration": 2.0, "channels": 2}
    assert [f["tau"] for f in m["frames"]] == [0.0, 0.5, 1.0, 1.5, 2.0]
    seen = set()
    for f in m["frames"]:
        # Every channel of both animations, sampled at the frame's time.
        want = spec_world_matrices(doc, [SLIDE, SPIN], f["tau"])
        assert [(n["node"], n["name"]) for n in f["nodes"]] == [(0, "slider"), (1, "spinner")]
        for n in f["nodes"]:
            got = np.array(n["world"], float).reshape(4, 4).T
            np.testing.assert_allclose(got, want[n["node"]], rtol=1e-12, atol=1e-12, err_msg=(n["name"], f["tau"]))
        static = tmp_path / f"static_{f['k']}.gltf"
        static.write_text(json.dumps(flattened(doc.json(), {n["node"]: n["world"] for n in f["nodes"]})))
        s_out = tmp_path / f"static_{f['k']}"
        assert vk("frames", "--mesh", static, "--camera", cam, "--fps", FPS, "--out", s_out, "--quiet",
                  "--backend", "cpu").code == 0
        s = json.loads((s_out / "frames.json").read_text())
        frame = (out / f["npy"]).read_bytes()
        assert frame == (s_out / s["frames"][0]["npy"]).read_bytes(), f["tau"]
        seen.add(frame)
    assert len(seen) == 5  # both move: every frame differs
    # --animation all is the same choice as the default: --resume takes it; one animation is not.
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", out, "--quiet", "--backend", "cpu",
           "--resume", "--animation", "all")
    assert r.code == 0, r.err
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", out, "--quiet", "--backend", "cpu",
           "--resume", "--animation", "0")
    assert r.code == 2 and "another --animation" in r.err, r.err


def test_info_names_what_plays(vk, scene):
    make, _ = scene
    path = make()
    listed = [{"index": 0, "name": "slide", "duration": 2.0, "channels": 1},
              {"index": 1, "name": "spin", "duration": 1.0, "channels": 1}]
    for choice, want in (([], "all"), (["--animation", "all"], "all"), (["--animation", "spin"], 1),
                         (["--animation", "none"], None)):
        r = vk("info", "--mesh", path, *choice)
        assert r.code == 0, r.err
        info = json.loads(r.out)
        assert info["animations"] == listed and info["animation"] == want, (choice, info)
    text = vk("info", "--mesh", path, "--format", "text").out
    assert 'animation 0 "slide": 2.0 s, 1 channels (chosen)' in text, text
    assert 'animation 1 "spin": 1.0 s, 1 channels (chosen)' in text, text


NOTE = ("plays animation 0 'slide' of 2, not all: animations 0 'slide' and 1 'shake' both target the "
        "translation of node 0 'slider' (choose with --animation INDEX|NAME)")


def test_conflicting_animations_default_to_the_first_and_say_so(vk, scene, tmp_path):
    make, cam = scene
    path = make(conflict=True)
    # The default plays "slide" alone (the spinner at rest), as --animation 0 does, and says
    # why on one line of stderr; --animation 0 says nothing.
    got, err = cast(vk, tmp_path, path, 1.5)
    assert_hits(got, ONLY["0"], "default")
    assert err.splitlines() == [f"vkpick: {path}: {NOTE}"], err
    assert cast(vk, tmp_path, path, 1.5, "--animation", "0") == (got, "")
    r = vk("info", "--mesh", path)
    assert r.code == 0 and json.loads(r.out)["animation"] == 0
    assert r.err.splitlines() == [f"vkpick: {path}: {NOTE}"], r.err
    r = vk("pick", "--mesh", path, "--camera", cam, "--pixel", "20,16", "--time", "1.5")
    assert r.code == 0 and r.err.splitlines() == [f"vkpick: {path}: {NOTE}"], r.err
    out = tmp_path / "frames"
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", out, "--quiet", "--backend", "cpu")
    assert r.code == 0, r.err
    m = json.loads((out / "frames.json").read_text())
    assert m["animation"] == {"index": 0, "name": "slide", "duration": 2.0, "channels": 1}
    # The second animation alone plays its own channels.
    got, _ = cast(vk, tmp_path, path, 1.5, "--animation", "shake")
    assert_hits(got, [MISS, MISS, MISS, MISS, (14, 1), MISS], "shake")  # slider held at y = 2


@pytest.mark.parametrize("command", ["info", "pick", "cast", "frames"])
def test_all_is_refused_where_two_animations_target_one_property(vk, scene, tmp_path, command):
    make, cam = scene
    path = make(conflict=True)
    args = {"info": ["info", "--mesh", path],
            "pick": ["pick", "--mesh", path, "--camera", cam, "--pixel", "1,1"],
            "cast": ["cast", "--mesh", path, "--rays", tmp_path / "ray.npy", "--out", tmp_path / "h.npy"],
            "frames": ["frames", "--mesh", path, "--camera", cam, "--out", tmp_path / "f"]}[command]
    np.save(tmp_path / "ray.npy", np.array([[0, 0, 10, 0, 0, -1]], dtype="<f4"))
    expect_input_error(vk(*args, "--animation", "all"), "conflict.gltf: --animation all",
                       "animations 0 'slide' and 1 'shake' both target the translation of node 0 'slider'",
                       "choose one with --animation index|name")
    assert not (tmp_path / "h.npy").exists() and not (tmp_path / "f").exists()


def test_all_and_none_of_a_mesh_without_animations(vk, tmp_path, write):
    obj = write("square.obj", "v -1 -1 -5\nv 1 -1 -5\nv 1 1 -5\nf 1 2 3\n")
    plain = vk("info", "--mesh", obj)
    for choice in ("all", "none"):
        r = vk("info", "--mesh", obj, "--animation", choice)
        assert r.code == 0 and r.out == plain.out, (choice, r.err)
    one = two_animations_doc().json()
    one.pop("animations")
    still = write("still.gltf", one)
    r = vk("info", "--mesh", still, "--animation", "all")
    assert r.code == 0 and "animation" not in json.loads(r.out), r.out
