"""`vkpick serve` on a scene that moves (an animated glTF file written here, and
builtin:orbit): every request is answered at its time as the CLI answers at that time
(`vkpick pick --time`, `vkpick select --time`, `vkpick frames`, `vkpick frames --images`),
whatever order the times come in, pipelined (the worker batches only requests of one
time), after a lost device is made again (it starts at time 0) and after a SIGHUP reload.
The CLI's own answers at a time are checked against the file flattened by hand at that
time in test_animation.py."""
import json
import re
import signal
import time

import pytest

from serve_support import HttpServer, StdioServer
from test_animation import CAMERA, FPS, animated_doc
from test_serve_image import get as get_image
from test_serve_stdio import pick_lines

PIXELS = [[x, y] for y in range(1, 36, 5) for x in range(2, 48, 6)]
# Back and forth, before the first key, between keys, after the last, and a repeat.
TAUS = [1.5, 0.0, 0.75, 2.25, 0.25, 1.5]
BACKENDS = [(), ("--backend", "cpu"), ("--accel", "brute")]


@pytest.fixture
def animated(tmp_path):
    path = tmp_path / "animated.gltf"
    path.write_text(json.dumps(animated_doc().json()))
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(CAMERA))
    return path, cam


def cli_pick(vk, mesh, cam, tau, pixels, *extra):
    return pick_lines(vk, mesh, pixels, time=repr(tau), camera=cam, extra=extra)


def as_cast(record):
    """A pick record as a cast of its ray answers it (no pixel, time or ray)."""
    return {k: v for k, v in record.items() if k not in ("pixel", "time", "ray")}


@pytest.mark.parametrize("backend", BACKENDS, ids=["bvh", "cpu", "brute"])
def test_picks_and_casts_at_their_times_are_the_clis(vk, animated, backend):
    path, cam = animated
    expect = {tau: cli_pick(vk, path, cam, tau, PIXELS, *backend) for tau in set(TAUS)}
    assert len({json.dumps(v) for v in expect.values()}) >= 4, "the scene should move"
    assert all(any(h["hit"] for h in v) for v in expect.values())
    with StdioServer(["--mesh", path, "--camera", cam, *backend]) as s:
        for tau in TAUS:
            r = s.request({"id": tau, "op": "pick", "time": tau, "pixels": PIXELS})
            assert r["hits"] == expect[tau], tau
        # Sent together: answered each at its own time.
        for i, tau in enumerate(TAUS * 2):
            s.send({"id": i, "op": "pick", "time": tau, "pixels": PIXELS})
        got = {}
        for _ in TAUS * 2:
            r = s.receive()
            got[r["id"]] = r
        for i, tau in enumerate(TAUS * 2):
            assert got[i]["hits"] == expect[tau], (i, tau)
        # A cast of the pixels' rays at a time answers as the picks at that time.
        for tau in (2.25, 0.25, 0.0):
            rays = [h["ray"]["origin"] + h["ray"]["direction"] for h in expect[tau]]
            r = s.request({"id": "c", "op": "cast", "time": tau, "rays": rays})
            assert r["hits"] == [as_cast(h) for h in expect[tau]], tau
        # Without a time, at 0.
        rays = [h["ray"]["origin"] + h["ray"]["direction"] for h in expect[0.0]]
        assert s.request({"op": "cast", "rays": rays})["hits"] == [as_cast(h) for h in expect[0.0]]
        info = s.request({"op": "info"})
        assert info["mesh"]["moves"] is True and info["mesh"]["duration"] == 2.0
        assert s.close() == 0
    assert "validation:" not in s.stderr


def test_select_and_frames_at_their_times_are_the_clis(vk, animated, tmp_path):
    path, cam = animated
    cli_out = tmp_path / "cli"
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", cli_out, "--quiet")
    assert r.code == 0, r.err
    frames = json.loads((cli_out / "frames.json").read_text())["frames"]
    served = tmp_path / "served"
    served.mkdir()
    with StdioServer(["--mesh", path, "--camera", cam, "--out-root", served]) as s:
        for f in reversed(frames):
            r = s.request({"id": f["k"], "op": "frame", "time": f["tau"], "path": f["npy"]})
            assert "error" not in r, r
            assert (served / f["npy"]).read_bytes() == (cli_out / f["npy"]).read_bytes(), f["k"]
        for tau in (1.5, 0.0, 0.75):
            r = vk("select", "--mesh", path, "--camera", cam, "--time", repr(tau), "--rect", "0,0,47,35")
            assert r.code == 0, r.err
            want = json.loads(r.out)
            got = s.request({"id": "s", "op": "select", "time": tau, "rect": [0, 0, 47, 35]})
            assert {k: v for k, v in got.items() if k not in ("id", "mesh_hash")} == want, tau
        assert s.close() == 0


def test_requests_between_a_frames_pieces_leave_it_at_its_time(vk, animated, tmp_path):
    # A frame of three pieces (2^18 pixels each) at 2.0, with picks at 0 sent right after
    # it: the worker serves them between the pieces, moving the scene to 0, and must move
    # it back to 2.0 for the rest of the frame.
    path, _ = animated
    cam = tmp_path / "big.json"
    cam.write_text(json.dumps(dict(CAMERA, width=1024, height=768)))
    cli_out = tmp_path / "cli"
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", 1, "--out", cli_out, "--quiet")
    assert r.code == 0, r.err
    last = json.loads((cli_out / "frames.json").read_text())["frames"][-1]
    assert last["tau"] == 2.0
    pixels = [[x, y] for y in range(5, 768, 150) for x in range(7, 1024, 200)]
    expect = cli_pick(vk, path, cam, 0.0, pixels)
    served = tmp_path / "served"
    served.mkdir()
    with StdioServer(["--mesh", path, "--camera", cam, "--out-root", served]) as s:
        s.send({"id": "frame", "op": "frame", "time": 2.0, "path": "f.npy"})
        for i in range(8):
            s.send({"id": i, "op": "pick", "time": 0.0, "pixels": pixels})
        got = {}
        for _ in range(9):
            r = s.receive()
            got[r["id"]] = r
        assert "error" not in got["frame"], got["frame"]
        assert (served / "f.npy").read_bytes() == (cli_out / last["npy"]).read_bytes()
        for i in range(8):
            assert got[i]["hits"] == expect, i
        assert s.close() == 0


def test_images_at_their_times_are_the_clis_pictures(vk, animated, tmp_path):
    path, cam = animated
    cli_out = tmp_path / "cli"
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", cli_out, "--images", "all",
           "--quiet")
    assert r.code == 0, r.err
    with HttpServer(["--mesh", path, "--camera", cam]) as s:
        for k in (8, 0, 5):
            for kind in ("shaded", "ids"):
                status, body, _ = get_image(s, f"/v1/image?time={k / FPS!r}&kind={kind}")
                assert status == 200, body
                assert body == (cli_out / f"frame_{k:05d}.{kind}.png").read_bytes(), (k, kind)
        assert s.stop() == 0


def test_a_recovered_device_and_a_reload_move_the_scene_again(vk, animated):
    path, cam = animated
    expect = {tau: cli_pick(vk, path, cam, tau, PIXELS) for tau in set(TAUS)}
    with StdioServer(["--mesh", path, "--camera", cam, "--recovery-backoff-ms", "50"],
                     env={"VKPICK_FAULT": "device_lost_once@3"}) as s:
        lost = 0
        for tau in TAUS:
            for _ in range(200):
                r = s.request({"op": "pick", "time": tau, "pixels": PIXELS})
                if "error" not in r:
                    break
                assert r["error"]["code"] == "device_lost", r
                lost += 1
                time.sleep(0.05)
            assert r["hits"] == expect[tau], tau
        assert lost >= 1, "the injected loss should have failed a request"
        health = s.request({"op": "health"})
        assert health["device"]["recoveries"] == 1, health
        # SIGHUP reads the file again; the new scene moves too.
        s.signal(signal.SIGHUP)
        s.wait_stderr(r"scene reloaded")
        for tau in (2.25, 0.75):
            assert s.request({"op": "pick", "time": tau, "pixels": PIXELS})["hits"] == expect[tau], tau
        assert s.close() == 0


def test_builtin_orbit(vk):
    pixels = [[x, y] for y in range(20, 240, 45) for x in range(30, 320, 55)]  # its camera is 320x240
    with StdioServer(["--mesh", "builtin:orbit"]) as s:
        for tau in (3.0, 0.5, 2.0):
            r = s.request({"op": "pick", "time": tau, "pixels": pixels})
            assert r["hits"] == cli_pick(vk, "builtin:orbit", None, tau, pixels), tau
        assert s.close() == 0


def test_every_animation_plays_together_at_start_and_after_a_reload(vk, tmp_path):
    """The service chooses as the CLI does (test_animation_all.py's files, with its answers
    worked out by hand): by default both animations of the file without a conflict, the
    first of the conflicting file with its line on stderr, at start and after a reload;
    `--animation all` refuses the conflicting file at start and on reload."""
    from test_animation_all import BOTH, CAMERA as CAM, NOTE, ONLY, RAYS, assert_hits, two_animations_doc
    root = tmp_path / "root"
    root.mkdir()
    (root / "two.gltf").write_text(json.dumps(two_animations_doc().json()))
    (root / "conflict.gltf").write_text(json.dumps(two_animations_doc(conflict=True).json()))
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(CAM))
    rays = [[x, y, 10, 0, 0, -1] for x, y in RAYS]

    def cast(s, tau):
        status, r, _ = s.call("POST", "/v1/cast", {"time": tau, "rays": rays})
        assert status == 200, r
        return [(h["t"], h["triangle"]) if h["hit"] else None for h in r["hits"]]

    def playing(s):
        mesh = s.call("GET", "/v1/info")[1]["mesh"]
        return mesh["animation"], [a["name"] for a in mesh["animations"]]

    token = "animation-test-token-0123456789"
    with HttpServer(["--mesh", root / "two.gltf", "--camera", cam, "--scene-root", root], token=token) as s:
        assert playing(s) == ("all", ["slide", "spin"])
        for tau, want in BOTH.items():
            assert_hits(cast(s, tau), want, tau)
        status, r, _ = s.call("PUT", "/v1/scene", {"mesh": "conflict.gltf"})
        assert status == 200, r
        s.wait_stderr("vkpick serve: " + re.escape(f"{root / 'conflict.gltf'}: {NOTE}"))
        assert playing(s) == (0, ["slide", "shake"])
        assert_hits(cast(s, 1.5), ONLY["0"], "the first after the reload")
        assert s.stop() == 0
    with HttpServer(["--mesh", root / "two.gltf", "--camera", cam, "--scene-root", root,
                     "--animation", "all"], token=token) as s:
        status, r, _ = s.call("PUT", "/v1/scene", {"mesh": "conflict.gltf"})
        assert status == 422 and r["error"]["code"] == "bad_scene", r
        assert "--animation all: animations 0 'slide' and 1 'shake' both target the translation" in \
            r["error"]["message"], r
        assert playing(s) == ("all", ["slide", "spin"])
        assert s.stop() == 0
    r = vk("serve", "--mesh", root / "conflict.gltf", "--camera", cam, "--animation", "all")
    assert r.code == 2 and "both target the translation of node 0 'slider'" in r.err, r.err
