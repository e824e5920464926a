"""Moving scenes in the Python package: an animated glTF file (written here, with the
end-to-end tests' writer) and builtin:orbit answer every request at its time as the CLI
does (`vkpick frames`, `vkpick pick --time`), and as a static Scene of the file flattened
at that time does (every mesh node a root with its world matrix, as `vkpick frames`
recorded it; tests/e2e/test_animation.py checks those matrices against a float64 sampler
of the glTF specification). Requests go back and forth in time, and from two threads."""
import json
import pickle
import threading
import warnings

import numpy as np
import pytest

import vkpick
from conftest import run_cli, write_json
from test_animation import CAMERA, FPS, animated_doc, flattened

KEYS = ("t_hit", "primitive_ids", "geometry_ids", "primitive_uvs", "primitive_normals", "points")


@pytest.fixture
def animated(tmp_path):
    """The animated file, its camera, and `vkpick frames` of it at FPS."""
    doc = animated_doc()
    path = write_json(tmp_path / "animated.gltf", doc.json())
    cam = write_json(tmp_path / "cam.json", CAMERA)
    out = tmp_path / "cli"
    run_cli("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", out, "--quiet")
    manifest = json.loads((out / "frames.json").read_text())
    return doc, path, cam, out, manifest


def flat_file(tmp_path, doc, frame):
    """The animated file flattened at a frame's time, from the matrices frames.json gives."""
    recorded = {n["node"]: n["world"] for n in frame["nodes"]}
    return write_json(tmp_path / f"flat_{frame['k']}.gltf", flattened(doc.json(), recorded))


def test_frames_picks_and_casts_follow_the_time(animated, tmp_path):
    doc, path, cam_file, out, manifest = animated
    frames = manifest["frames"]
    assert len(frames) >= 5
    scene = vkpick.Scene(path)
    assert scene.moves and scene.duration > 0
    cam = vkpick.Camera.from_json(cam_file)
    # Back and forth in time: each frame is `vkpick frames`' bytes.
    order = [len(frames) - 1, 0, 2, 1, len(frames) - 1, 3, 0]
    for k in order:
        f = frames[k]
        got = scene.frame(cam, f["tau"])
        assert got.tobytes() == (out / f["npy"]).read_bytes()[-got.nbytes:], f"frame {k}"
    # The frames differ (the scene moved), so the comparison above can fail.
    assert len({(out / f["npy"]).read_bytes() for f in frames}) >= 4
    # Picks: `vkpick pick --time` records, at pixels on moving triangles (whose hit differs
    # from frame 0's; the records' points and normals are those of the triangles at that
    # time) and a few others.
    at0 = np.load(out / frames[0]["npy"])
    for k in (3, len(frames) - 1):
        tau = frames[k]["tau"]
        now = np.load(out / frames[k]["npy"])
        ys, xs = np.nonzero((now["prim"] >= 0) & ((now["prim"] != at0["prim"]) | (now["t"] != at0["t"])))
        assert len(xs) >= 8, f"frame {k}: too few pixels on moving triangles"
        pick = np.linspace(0, len(xs) - 1, 10).astype(int)
        pixels = [(int(xs[i]), int(ys[i])) for i in pick] + [(2, 1), (47, 35), (24, 30)]
        text, _ = run_cli("pick", "--mesh", path, "--camera", cam_file, "--time", repr(tau), "--format", "json",
                          *[a for p in pixels for a in ("--pixel", f"{p[0]},{p[1]}")])
        cli = [json.loads(line) for line in text.splitlines()]
        assert scene.pick(cam, tau, pixels) == cli, f"frame {k}"
    # Casts at a time are the flattened file's casts, every output.
    for k in (2, 0, len(frames) - 1, 2):
        f = frames[k]
        rays = cam.rays(f["tau"])
        got = scene.cast_rays(rays, time=f["tau"])
        want = vkpick.Scene(flat_file(tmp_path, doc, f)).cast_rays(rays)
        for key in KEYS:
            np.testing.assert_array_equal(got[key], want[key], err_msg=f"frame {k} {key}")
        assert (got["primitive_ids"] != vkpick.INVALID_ID).any()
        occluded = scene.test_occlusions(rays, time=f["tau"])
        np.testing.assert_array_equal(occluded, want["primitive_ids"] != vkpick.INVALID_ID)
    # Without a time, the scene as it is at 0.
    at0 = scene.cast_rays(cam.rays(0.0))
    np.testing.assert_array_equal(at0["primitive_ids"], scene.cast_rays(cam.rays(0.0), time=0.0)["primitive_ids"])


def test_render_frames_is_vkpick_frames(animated, tmp_path):
    doc, path, cam_file, out, manifest = animated
    scene = vkpick.Scene(path)
    py_out = tmp_path / "py"
    py_out.mkdir()
    names = scene.render_frames(vkpick.Camera.from_json(cam_file), py_out, fps=FPS, images="ids")
    # The static camera's frames last as long as the scene's animation, as in the CLI.
    assert len(names) == len(manifest["frames"])
    for f, written in zip(manifest["frames"], names):
        assert written[-1] == f["npy"]
        assert (py_out / f["npy"]).read_bytes() == (out / f["npy"]).read_bytes(), f["k"]


def test_builtin_orbit_moves_as_the_cli_says(tmp_path):
    scene = vkpick.Scene("builtin:orbit")
    cam = scene.camera
    cam_file = write_json(tmp_path / "cam.json", cam.to_dict())
    out = tmp_path / "cli"
    run_cli("frames", "--mesh", "builtin:orbit", "--fps", 1, "--out", out, "--quiet")
    manifest = json.loads((out / "frames.json").read_text())
    assert len(manifest["frames"]) == 5
    for f in reversed(manifest["frames"]):
        got = scene.frame(cam, f["tau"])
        assert got.tobytes() == (out / f["npy"]).read_bytes()[-got.nbytes:], f["k"]
    text, _ = run_cli("pick", "--mesh", "builtin:orbit", "--camera", cam_file, "--time", "2.5", "--format", "json",
                      "--pixel", "160,120", "--pixel", "100,80")
    assert scene.pick(cam, 2.5, [(160, 120), (100, 80)]) == [json.loads(line) for line in text.splitlines()]


def test_threads_at_different_times_get_their_own_answers(animated):
    doc, path, cam_file, out, manifest = animated
    scene = vkpick.Scene(path)
    cam = vkpick.Camera.from_json(cam_file)
    taus = [f["tau"] for f in manifest["frames"]]
    want = {tau: scene.cast_rays(cam.rays(tau), time=tau)["primitive_ids"] for tau in taus}
    assert len({w.tobytes() for w in want.values()}) >= 4
    errors = []

    def work(offset):
        try:
            for i in range(12):
                tau = taus[(i + offset) % len(taus)]
                np.testing.assert_array_equal(scene.cast_rays(cam.rays(tau), time=tau)["primitive_ids"], want[tau])
        except Exception as e:  # noqa: BLE001 (reported below)
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in (0, 3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors


def test_the_animation_is_chosen_as_the_cli_chooses_it(animated, tmp_path):
    doc, path, cam_file, out, manifest = animated
    cam = vkpick.Camera.from_json(cam_file)
    first, last = manifest["frames"][0]["tau"], manifest["frames"][-1]["tau"]
    rest = vkpick.Scene(path, animation="none")
    assert not rest.moves and rest.duration == 0
    rest_out = tmp_path / "rest"
    run_cli("frames", "--mesh", path, "--camera", cam_file, "--animation", "none", "--fps", 1, "--out", rest_out,
            "--quiet")
    rest_npy = (rest_out / "frame_00000.npy").read_bytes()
    for tau in (first, last):
        got = rest.frame(cam, tau)
        assert got.tobytes() == rest_npy[-got.nbytes:]
    by_index = vkpick.Scene(path, animation=0)
    by_name = vkpick.Scene(path, animation="wave")
    for s in (by_index, by_name):
        assert s.frame(cam, last).tobytes() == vkpick.Scene(path).frame(cam, last).tobytes()
    assert by_index.frame(cam, last).tobytes() != rest.frame(cam, last).tobytes()
    # A Scene travels with its animation.
    again = pickle.loads(pickle.dumps(rest))
    assert not again.moves
    with pytest.raises(ValueError, match="no animation named 'nope'"):
        vkpick.Scene(path, animation="nope")
    with pytest.raises(ValueError, match="animation: expected"):
        vkpick.Scene(path, animation=1.5)
    with pytest.raises(ValueError, match="no animations"):
        vkpick.Scene("builtin:room", animation=0)
    with pytest.raises(ValueError, match="time is not finite"):
        vkpick.Scene(path).cast_rays(cam.rays(0.0), time=float("nan"))


def hand_hits(scene, tau):
    """test_animation_all's rays cast at tau, as (t, prim) or None (a miss)."""
    from test_animation_all import RAYS
    r = scene.cast_rays(np.array([[x, y, 10, 0, 0, -1] for x, y in RAYS], dtype=np.float32), time=tau)
    return [None if p == vkpick.INVALID_ID else (float(t), int(p)) for t, p in zip(r["t_hit"], r["primitive_ids"])]


def test_every_animation_plays_together_as_the_cli_says(tmp_path):
    """The answers test_animation_all.py works out by hand for the CLI: the default (no
    conflict) and "all" play both animations, an index one; where two animations move one
    node property the default plays the first with a warning and "all" is refused."""
    from test_animation_all import BOTH, NOTE, ONLY, assert_hits, two_animations_doc
    two = write_json(tmp_path / "two.gltf", two_animations_doc().json())
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no conflict: nothing to say
        scenes = [vkpick.Scene(two), vkpick.Scene(two, animation="all")]
    for scene in scenes + [pickle.loads(pickle.dumps(scenes[1]))]:
        assert scene.animation == "all" and scene.moves and scene.duration == 2.0
        for tau, want in BOTH.items():
            assert_hits(hand_hits(scene, tau), want, tau)
    one = vkpick.Scene(two, animation="spin")
    assert one.animation == 1 and one.duration == 1.0
    assert_hits(hand_hits(one, 1.5), ONLY["1"], "spin")
    assert vkpick.Scene(two, animation="none").animation is None
    conflict = write_json(tmp_path / "conflict.gltf", two_animations_doc(conflict=True).json())
    with pytest.warns(UserWarning) as caught:
        first = vkpick.Scene(conflict)
    assert [str(w.message) for w in caught] == [f"{conflict}: {NOTE}"]
    assert first.animation == 0
    assert_hits(hand_hits(first, 1.5), ONLY["0"], "default")
    with pytest.raises(ValueError, match="--animation all: animations 0 'slide' and 1 'shake' both target the "
                                         "translation of node 0 'slider'"):
        vkpick.Scene(conflict, animation="all")
