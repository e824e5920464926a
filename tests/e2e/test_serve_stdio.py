"""`vkpick serve` over stdio (JSON Lines): every op and every error, answers equal to
`vkpick pick`, ordering, shutdown, signals and device failures."""
import json
import math
import os
import signal
import struct

import pytest

from conftest import SQUARE_OBJ, STATIC_CAMERA
from npy_support import load_hits
from serve_support import StdioServer


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]

ROOM_PIXELS = [[x, y] for x in range(3, 640, 91) for y in range(7, 480, 83)]


@pytest.fixture
def square(write):
    return write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)


def pick_lines(vk, mesh, pixels, time=None, camera=None, backend=None, extra=()):
    """`vkpick pick`'s records of the pixels: what the service must answer, byte for byte."""
    args = ["pick", "--mesh", mesh, *extra]
    if camera:
        args += ["--camera", camera]
    if time is not None:
        args += ["--time", time]
    if backend:
        args += ["--backend", backend]
    for x, y in pixels:
        args += ["--pixel", f"{x},{y}"]
    r = vk(*args)
    assert r.code == 0, r.err
    return r.json_lines()


def test_pick_equals_vkpick_pick(vk):
    with StdioServer(["--mesh", "builtin:room"]) as s:
        for tau in (0, 1.5, 4):
            r = s.request({"id": f"t{tau}", "op": "pick", "time": tau, "pixels": ROOM_PIXELS})
            assert r["id"] == f"t{tau}"
            expect = pick_lines(vk, "builtin:room", ROOM_PIXELS, time=tau)
            # The same objects, field for field, float for float.
            assert r["hits"] == expect
            assert sum(h["hit"] for h in r["hits"]) > len(ROOM_PIXELS) // 2
        # time defaults to 0, as for `vkpick pick`.
        r = s.request({"op": "pick", "pixels": [[320, 240]]})
        assert r["id"] is None and r["hits"] == pick_lines(vk, "builtin:room", [[320, 240]])
        assert s.close() == 0


def test_pick_cpu_backend_equals_vkpick_pick(vk, square):
    mesh, cam = square
    pixels = [[50, 50], [45, 45], [0, 0], [99, 99], [30, 70]]
    with StdioServer(["--mesh", mesh, "--camera", cam, "--backend", "cpu"]) as s:
        r = s.request({"id": 1, "op": "pick", "pixels": pixels})
        assert r["hits"] == pick_lines(vk, mesh, pixels, camera=cam)
        assert s.close() == 0


def test_cast_hand_computed(square):
    mesh, cam = square
    with StdioServer(["--mesh", mesh, "--camera", cam]) as s:
        rays = [
            # Below the diagonal y = x: triangle 0 (v0, v1, v2). A direction of length 2, so
            # t = 2.5 (units of |d|); p - v0 = (1.5, 0.5) = a (2, 0) + b (2, 2): a = 0.5, b = 0.25.
            {"origin": [0.5, -0.5, 0], "direction": [0, 0, -2]},
            # Above the diagonal: triangle 1 (v0, v2, v3), unit direction, t = 5.
            [-0.5, 0.5, 0, 0, 0, -1],
            # tmax before the square, tmin past it: misses.
            {"origin": [0.5, -0.5, 0], "direction": [0, 0, -1], "tmax": 4.9},
            [0.5, -0.5, 0, 0, 0, -1, 5.1, 100],
            # Pointing away, and beside the square.
            {"origin": [0, 0, 0], "direction": [0, 0, 1]},
            {"origin": [3, 0, 0], "direction": [0, 0, -1], "tmin": None, "tmax": None},
            # From behind (both faces count), tmin/tmax bracketing the hit.
            {"origin": [0.5, -0.5, -10], "direction": [0, 0, 1], "tmin": 4.9, "tmax": 5.1},
        ]
        r = s.request({"id": "c", "op": "cast", "rays": rays})
        h = r["hits"]
        assert len(h) == len(rays)
        assert set(h[0]) == {"hit", "triangle", "object", "t", "point", "barycentric", "normal"}
        assert h[0]["hit"] and h[0]["triangle"] == 0 and h[0]["t"] == 2.5
        assert h[0]["barycentric"] == pytest.approx([0.5, 0.25, 0.25], abs=1e-6)
        assert h[0]["point"] == pytest.approx([0.5, -0.5, -5], abs=1e-6)
        assert h[0]["object"] == {"id": 0, "name": "square"}
        assert h[1]["hit"] and h[1]["triangle"] == 1 and h[1]["t"] == 5
        for miss in h[2:6]:
            assert miss == {"hit": False, "triangle": None, "object": None, "t": None, "point": None,
                            "barycentric": None, "normal": None}
        assert h[6]["hit"] and h[6]["t"] == pytest.approx(5, rel=1e-6)
        assert s.close() == 0


def test_cast_equals_cpu_backend():
    import random
    rng = random.Random(5)
    rays = []
    for _ in range(300):
        o = [rng.uniform(-1, 1), rng.uniform(0.5, 2.5), rng.uniform(-1, 4)]
        d = [rng.uniform(-1, 1) * 3, rng.uniform(-1, 1) * 3, rng.uniform(-1, 1) * 3]
        rays.append({"origin": o, "direction": d})
    answers = []
    for backend in ("vulkan", "cpu"):
        with StdioServer(["--mesh", "builtin:room", "--backend", backend]) as s:
            answers.append(s.request({"op": "cast", "rays": rays})["hits"])
            assert s.close() == 0
    gpu, cpu = answers
    assert sum(h["hit"] for h in gpu) > 100
    for g, c in zip(gpu, cpu):
        assert g["triangle"] == c["triangle"]
        if g["hit"]:
            assert g["t"] == pytest.approx(c["t"], rel=1e-5)


def test_camera_replaces_the_animation(vk, square, write):
    mesh, cam = square
    moved = dict(STATIC_CAMERA, eye=[0.5, 0.5, 0], at=[0.5, 0.5, -1], width=20, height=10)
    moved_file = write("moved.json", moved)
    with StdioServer(["--mesh", mesh, "--camera", cam]) as s:
        # In order: the pick after the camera line sees the new camera, the one before not.
        s.send({"id": 1, "op": "pick", "pixels": [[50, 50]]})
        s.send({"id": 2, "op": "camera", "camera": moved})
        s.send({"id": 3, "op": "pick", "pixels": [[10, 5]]})
        s.send({"id": 4, "op": "pick", "pixels": [[50, 50]]})
        r1, r2, r3, r4 = (s.receive() for _ in range(4))
        assert r1["hits"] == pick_lines(vk, mesh, [[50, 50]], camera=cam)
        assert r2["id"] == 2 and r2["camera"]["eye"] == [0.5, 0.5, 0] and r2["camera"]["width"] == 20
        assert r3["hits"] == pick_lines(vk, mesh, [[10, 5]], camera=moved_file)
        assert r4["error"]["code"] == "out_of_viewport"
        # A bad camera is refused and the old one stays.
        bad = s.request({"id": 5, "op": "camera", "camera": dict(moved, fov=3)})
        assert bad["error"]["code"] == "bad_request" and "fov" in bad["error"]["message"]
        bad = s.request({"id": 6, "op": "camera", "camera": dict(moved, at=[0.5, 0.5, 0])})
        assert bad["error"]["code"] == "bad_request"
        info = s.request({"op": "info"})
        assert info["camera"]["width"] == 20
        assert s.close() == 0


def test_camera_with_a_repeated_key_is_refused(square):
    # The camera op reads its camera by the camera file's rules: a key given twice is an
    # error (the parser alone would keep the last one silently), and the old camera stays.
    mesh, cam = square
    with StdioServer(["--mesh", mesh, "--camera", cam]) as s:
        repeated = json.dumps(STATIC_CAMERA)[:-1] + ', "width": 20}'
        bad = s.request('{"op": "camera", "camera": ' + repeated + "}")
        assert bad["error"]["code"] == "bad_request"
        assert 'duplicate key "width"' in bad["error"]["message"]
        info = s.request({"op": "info"})
        assert info["camera"]["width"] == STATIC_CAMERA["width"]
        assert s.close() == 0


def test_animated_camera_time_errors(square):
    mesh, _ = square
    with StdioServer(["--mesh", "builtin:room"]) as s:
        r = s.request({"id": 1, "op": "pick", "time": 4.5, "pixels": [[1, 1]]})
        assert r["error"]["code"] == "bad_request" and "4.5" in r["error"]["message"]
        r = s.request({"id": 2, "op": "pick", "time": -1, "pixels": [[1, 1]]})
        assert r["error"]["code"] == "bad_request"
        assert s.close() == 0


def test_frame_writes_under_out_root(vk, tmp_path):
    root = tmp_path / "out"
    root.mkdir()
    with StdioServer(["--mesh", "builtin:tri", "--out-root", root]) as s:
        r = s.request({"id": "f", "op": "frame", "time": 0, "path": "a/b/frame.npy"})
        assert r["id"] == "f" and r["path"] == "a/b/frame.npy" and r["shape"] == [120, 160]
        shape, hits = load_hits(root / "a/b/frame.npy")  # checks the dtype and the size
        assert shape == (120, 160)
        assert r["hits"] == sum(h[1] >= 0 for h in hits) and r["hits"] > 1000
        assert r["pixels"] == 160 * 120
        assert hits[0] == (math.inf, -1, 0, 0)  # the top-left corner misses
        # The same answers as `vkpick pick`, pixel by pixel (row 0 is the top row).
        pixels = [[80, 60], [10, 10], [80, 30], [100, 90]]
        for (x, y), line in zip(pixels, pick_lines(vk, "builtin:tri", pixels)):
            t, prim, a, b = hits[y * 160 + x]
            assert (prim if prim >= 0 else None) == line["triangle"]
            if line["hit"]:
                assert t == f32(line["t"]) and a == f32(line["barycentric"][0])
        # Never overwritten unless asked; then replaced atomically.
        r = s.request({"op": "frame", "path": "a/b/frame.npy"})
        assert r["error"]["code"] == "exists"
        r = s.request({"op": "frame", "path": "a/b/frame.npy", "overwrite": True})
        assert r["hits"] > 1000
        # No temporary files are left behind.
        assert sorted(os.listdir(root / "a/b")) == ["frame.npy"]
        assert s.close() == 0


def test_frame_paths_never_leave_out_root(tmp_path):
    root = tmp_path / "out"
    root.mkdir()
    outside = tmp_path / "outside"
    outside.mkdir()
    (root / "escape").symlink_to(outside)
    (root / "file").write_text("x")
    with StdioServer(["--mesh", "builtin:tri", "--out-root", root]) as s:
        for path in ["/tmp/x.npy", str(outside / "x.npy"), "../x.npy", "a/../../x.npy", "a/./x.npy",
                     "", "a//x.npy", "escape/x.npy", "file/x.npy", "x" * 300]:
            r = s.request({"op": "frame", "path": path})
            assert r["error"]["code"] == "bad_path", (path, r)
        r = s.request({"op": "frame", "path": 5})
        assert r["error"]["code"] == "bad_request"
        r = s.request({"op": "frame"})
        assert r["error"]["code"] == "bad_request"
        assert s.close() == 0
    assert os.listdir(outside) == []
    assert sorted(os.listdir(root)) == ["escape", "file"]


def test_frame_needs_out_root():
    with StdioServer(["--mesh", "builtin:tri"]) as s:
        r = s.request({"id": 1, "op": "frame", "path": "x.npy"})
        assert r["error"]["code"] == "forbidden" and "--out-root" in r["error"]["message"]
        assert s.close() == 0


def test_info_and_health(square):
    mesh, cam = square
    with StdioServer(["--mesh", mesh, "--camera", cam, "--max-rays", "1000"]) as s:
        s.request({"op": "pick", "pixels": [[1, 1]]})
        s.request({"op": "pick", "pixels": [[1000, 1]]})
        info = s.request({"id": "i", "op": "info"})
        assert info["id"] == "i"
        assert info["mesh"]["triangles"] == 2 and info["mesh"]["objects"] == 1
        assert len(info["mesh"]["hash"]) == 16
        assert info["device"]["name"] and info["device"]["backend"] == "vulkan" and info["device"]["accel"] == "bvh"
        assert info["camera"]["eye"] == [0, 0, 0] and info["camera"]["width"] == 100
        assert info["limits"]["max_rays"] == 1000
        assert info["uptime_s"] > 0
        c = info["counters"]
        assert c["by_op"]["pick"] == 2 and c["errors"] == {"out_of_viewport": 1} and c["rays"] >= 1
        health = s.request({"id": 9, "op": "health"})
        assert health["id"] == 9 and health["status"] == "ok" and health["device"]["lost"] is False
        assert s.close() == 0


ERRORS = [
    (b"not json", "parse_error"),
    (b'{"op": "pick", "pixels": [[1, NaN]]}', "parse_error"),
    (b'{"op": "pick", "pixels": [[1, 2]]', "parse_error"),
    (b"[" * 100 + b"]" * 100, "parse_error"),
    (b'\xff\xfe{"op": "health"}', "parse_error"),
    (b'[1, 2]', "bad_request"),
    (b'{"id": 1}', "bad_request"),
    (b'{"op": 5}', "bad_request"),
    (b'{"op": "teleport"}', "unknown_op"),
    (b'{"op": "pick"}', "bad_request"),
    (b'{"op": "pick", "pixels": 3}', "bad_request"),
    (b'{"op": "pick", "pixels": [[1.5, 2]]}', "bad_request"),
    (b'{"op": "pick", "pixels": [[1, 2, 3]]}', "bad_request"),
    (b'{"op": "pick", "pixels": [["1", 2]]}', "bad_request"),
    (b'{"op": "pick", "pixels": [[1, 2]], "tme": 1}', "bad_request"),
    (b'{"op": "pick", "time": "now", "pixels": [[1, 2]]}', "bad_request"),
    (b'{"op": "pick", "time": 1e999, "pixels": [[1, 2]]}', "bad_request"),
    (b'{"op": "pick", "pixels": [[100, 0]]}', "out_of_viewport"),
    (b'{"op": "pick", "pixels": [[0, 100]]}', "out_of_viewport"),
    (b'{"op": "pick", "pixels": [[-1, 0]]}', "out_of_viewport"),
    (b'{"op": "pick", "pixels": [[99999999999, 0]]}', "out_of_viewport"),
    (b'{"op": "cast"}', "bad_request"),
    (b'{"op": "cast", "rays": [{"origin": [0, 0, 0]}]}', "bad_request"),
    (b'{"op": "cast", "rays": [{"origin": [0, 0, 0], "direction": [0, 0, 0]}]}', "bad_request"),
    (b'{"op": "cast", "rays": [{"origin": [0, 0, 1e999], "direction": [0, 0, 1]}]}', "bad_request"),
    (b'{"op": "cast", "rays": [{"origin": [0, 0, 1e39], "direction": [0, 0, 1]}]}', "bad_request"),
    (b'{"op": "cast", "rays": [{"origin": [0, 0], "direction": [0, 0, 1]}]}', "bad_request"),
    (b'{"op": "cast", "rays": [{"origin": [0, 0, 0], "direction": [0, 0, 1], "tmin": 2, "tmax": 1}]}',
     "bad_request"),
    (b'{"op": "cast", "rays": [[0, 0, 0, 0, 0]]}', "bad_request"),
    (b'{"op": "cast", "rays": [{"origin": [0, 0, 0], "direction": [0, 0, 1], "dir": 1}]}', "bad_request"),
    (b'{"op": "camera"}', "bad_request"),
    (b'{"op": "camera", "camera": []}', "bad_request"),
    (b'{"op": "health", "extra": 1}', "bad_request"),
    (b'{"op": "info", "id": {"a": 1}}', "bad_request"),
]


def test_every_error_is_answered_and_the_service_goes_on(square):
    mesh, cam = square
    with StdioServer(["--mesh", mesh, "--camera", cam]) as s:
        for i, (line, code) in enumerate(ERRORS):
            s.send(line)
            s.send({"id": i, "op": "pick", "pixels": [[50, 50]]})
        for i, (line, code) in enumerate(ERRORS):
            err = s.receive()
            assert set(err) == {"id", "error"}, (line, err)
            assert err["error"]["code"] == code, (line, err)
            assert err["error"]["message"]
            ok = s.receive()
            assert ok["id"] == i and ok["hits"][0]["hit"] is True
        # The id is echoed on errors when it could be read.
        r = s.request({"id": "x", "op": "pick", "pixels": [[500, 0]]})
        assert r["id"] == "x" and r["error"]["code"] == "out_of_viewport"
        r = s.request(b'{"id": 17, "op": "nope"}')
        assert r["id"] == 17 and r["error"]["code"] == "unknown_op"
        # Blank lines are skipped, not answered.
        s.send(b"   ")
        assert s.request({"op": "health"})["status"] == "ok"
        assert s.close() == 0


def test_limits(square):
    mesh, cam = square
    with StdioServer(["--mesh", mesh, "--camera", cam, "--max-rays", "4", "--max-request-bytes", "512"]) as s:
        r = s.request({"id": 1, "op": "pick", "pixels": [[1, 1]] * 5})
        assert r["id"] == 1 and r["error"]["code"] == "too_large" and "--max-rays" in r["error"]["message"]
        r = s.request({"id": 2, "op": "cast", "rays": [[0, 0, 0, 0, 0, -1]] * 5})
        assert r["error"]["code"] == "too_large"
        # A line past the byte limit is read past, never held, and answered.
        r = s.request(b'{"op": "pick", "pixels": [' + b"[1, 1], " * 10000 + b"[1, 1]]}")
        assert r["error"]["code"] == "too_large" and "--max-request-bytes" in r["error"]["message"]
        r = s.request({"id": 3, "op": "pick", "pixels": [[1, 1]] * 4})
        assert len(r["hits"]) == 4
        assert s.close() == 0


def test_shutdown_op_and_end_of_input(square):
    mesh, cam = square
    with StdioServer(["--mesh", mesh, "--camera", cam]) as s:
        s.send({"id": 1, "op": "pick", "pixels": [[50, 50]]})
        s.send({"id": 2, "op": "shutdown"})
        s.send({"id": 3, "op": "pick", "pixels": [[50, 50]]})  # after shutdown: not read
        assert s.wait() == 0
        lines = s.remaining()
        assert [r["id"] for r in lines] == [1, 2]
        assert lines[1]["shutting_down"] is True
    with StdioServer(["--mesh", mesh, "--camera", cam]) as s:
        # The last line may lack its newline.
        s.proc.stdin.write(b'{"id": 1, "op": "health"}')
        assert s.close() == 0
        assert s.remaining()[0]["id"] == 1


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_while_busy_finishes_in_flight(square, sig):
    mesh, cam = square
    # Each dispatch takes 40 ms, so requests are still in flight when the signal comes.
    with StdioServer(["--mesh", mesh, "--camera", cam, "--batch-window-us", "0"],
                     env={"VKPICK_FAULT": "slow@40"}) as s:
        n = 30
        for i in range(n):
            s.send({"id": i, "op": "pick", "pixels": [[50, 50]]})
        first = s.receive()
        s.signal(sig)
        assert s.wait() == 0
        rest = [first] + s.remaining()
        assert [r["id"] for r in rest] == list(range(len(rest)))
        assert all(r["hits"][0]["hit"] for r in rest)
        assert "shutting down" in s.stderr


def test_device_lost_is_reported_and_never_hangs(square):
    mesh, cam = square
    # device_lost@2 loses every device from the 2nd dispatch on: recovery fails (twice),
    # the service gives up and exits 3.
    with StdioServer(["--mesh", mesh, "--camera", cam, "--recovery-attempts", "2", "--recovery-backoff-ms", "300"],
                     env={"VKPICK_FAULT": "device_lost@2"}) as s:
        assert s.request({"op": "pick", "pixels": [[50, 50]]})["hits"][0]["hit"]
        r = s.request({"id": 2, "op": "pick", "pixels": [[50, 50]]})
        assert r["id"] == 2 and r["error"]["code"] == "device_lost"
        h = s.request({"op": "health"})
        assert h["status"] == "recovering" and h["device"]["lost"] is True, h
        assert "device lost" in h["device"]["last_error"]
        r = s.request({"id": 3, "op": "cast", "rays": [[0, 0, 0, 0, 0, -1]]})
        assert r["id"] == 3 and r["error"]["code"] == "device_lost"
        assert s.close() == 3


def test_out_of_device_memory_is_reported_and_the_service_recovers(square):
    mesh, cam = square
    with StdioServer(["--mesh", mesh, "--camera", cam], env={"VKPICK_FAULT": "out_of_device_memory@1"}) as s:
        r = s.request({"id": 1, "op": "pick", "pixels": [[50, 50]]})
        assert r["error"]["code"] == "out_of_device_memory"
        assert s.request({"op": "pick", "pixels": [[50, 50]]})["hits"][0]["hit"]
        h = s.request({"op": "health"})
        assert h["status"] == "ok" and h["device"]["out_of_device_memory"] == 1
        assert s.close() == 0


def test_request_timeout(square):
    mesh, cam = square
    with StdioServer(["--mesh", mesh, "--camera", cam, "--request-timeout-ms", "100"],
                     env={"VKPICK_FAULT": "slow@300"}) as s:
        s.send({"id": 1, "op": "pick", "pixels": [[50, 50]]})
        s.send({"id": 2, "op": "pick", "pixels": [[50, 50]]})
        s.send({"id": 3, "op": "health"})
        r1, r2, r3 = s.receive(), s.receive(), s.receive()
        assert r1["error"]["code"] == "timeout" and r2["error"]["code"] == "timeout"
        assert r3["id"] == 3 and "status" in r3
        assert s.close() == 0


def test_bad_serve_options(vk, square):
    mesh, cam = square
    for args in (["--listen", "0.0.0.0:0"], ["--listen", "127.0.0.1"], ["--listen", "127.0.0.1:99999"],
                 ["--allow-remote"], ["--token", "0123456789abcdef"],
                 ["--listen", "0.0.0.0:0", "--allow-remote"],
                 ["--listen", "127.0.0.1:0", "--token", "short"],
                 ["--out-root", "/nonexistent/folder"], ["--max-connections", "0"]):
        r = vk("serve", "--mesh", mesh, "--camera", cam, *args, timeout=60)
        assert r.code == 2, (args, r.err)
        assert r.err.startswith("vkpick: error: "), r.err


def _fuzz_lines(seed, count):
    """Random and mutated request lines, reproducible from the seed. None of them can be a
    valid shutdown request: the op is absent from the seeds and the vocabulary."""
    import random
    rng = random.Random(seed)
    seeds = [
        {"id": 1, "op": "pick", "time": 0, "pixels": [[50, 50], [0, 99]]},
        {"id": "a", "op": "cast", "rays": [{"origin": [0, 0, 0], "direction": [0, 0, -1], "tmin": 0, "tmax": 9}]},
        {"op": "cast", "rays": [[0.5, -0.5, 0, 0, 0, -2], [0, 0, 0, 0, 0, -1, 1, 2]]},
        {"id": 3, "op": "camera", "camera": STATIC_CAMERA},
        {"id": 4, "op": "frame", "time": 0, "path": "f.npy"},
        {"id": None, "op": "info"},
        {"op": "health"},
    ]
    seed_lines = [json.dumps(s).encode() for s in seeds]
    words = [b"op", b"pick", b"cast", b"camera", b"frame", b"info", b"health", b"pixels", b"rays", b"origin",
             b"direction", b"tmin", b"tmax", b"time", b"path", b"id", b"overwrite", b"eye", b"at", b"width"]
    extremes = [b"1e308", b"-1", b"4294967296", b"1e-320", b"-0", b"1e999", b"null", b"true", b"[]", b"{}",
                b'""', b"NaN", b"Infinity", b"18446744073709551616", b"0.5", b'"\\u0000"', b'"\\ud800"']

    def random_value(depth=0):
        k = rng.randrange(7 if depth < 4 else 4)
        if k == 0:
            return rng.choice([0, 1, -1, 99, 100, 2 ** 32, 1.5, -1e30])
        if k == 1:
            return rng.choice([w.decode() for w in words] + ["", "\u00e9", "../x"])
        if k == 2:
            return rng.choice([None, True, False])
        if k == 3:
            return rng.random() * 200 - 50
        if k == 4:
            return [random_value(depth + 1) for _ in range(rng.randrange(4))]
        return {rng.choice(words).decode(): random_value(depth + 1) for _ in range(rng.randrange(4))}

    lines = []
    for _ in range(count):
        kind = rng.randrange(8)
        line = bytearray(rng.choice(seed_lines))
        if kind == 0:  # random bytes
            line = bytearray(rng.randbytes(rng.randrange(1, 80)))
        elif kind == 1:  # a random JSON object with plausible keys
            obj = {rng.choice(words).decode(): random_value() for _ in range(rng.randrange(1, 5))}
            if rng.random() < 0.7:
                obj["op"] = rng.choice(["pick", "cast", "camera", "frame", "info", "health"])
            line = bytearray(json.dumps(obj).encode())
        else:  # mutations of a valid line
            for _ in range(rng.randrange(1, 4)):
                m = rng.randrange(6)
                pos = rng.randrange(len(line) + 1)
                if m == 0 and line:
                    line[min(pos, len(line) - 1)] = rng.randrange(256)
                elif m == 1:
                    line[pos:pos] = rng.choice(extremes + words)
                elif m == 2:
                    del line[pos:pos + rng.randrange(1, 10)]
                elif m == 3:
                    line[pos:pos] = line[rng.randrange(len(line) + 1):][:rng.randrange(1, 20)]
                elif m == 4:
                    line = line[:pos]
                else:
                    other = rng.choice(seed_lines)
                    line = line[:pos] + other[rng.randrange(len(other)):]
        lines.append(bytes(line).replace(b"\n", b" "))
    return lines


def test_fuzz_request_parser(square):
    """A few thousand random and mutated lines: no crash, every line answered, in order."""
    import subprocess
    from conftest import VKPICK
    mesh, cam = square
    lines = _fuzz_lines(seed=20240605, count=3000)
    data = b"\n".join(lines) + b'\n{"id": "last", "op": "health"}\n'
    expected = sum(1 for line in lines if line.strip(b" \t\r")) + 1
    proc = subprocess.run([VKPICK, "serve", "--mesh", mesh, "--camera", cam], input=data,
                          capture_output=True, timeout=300)
    err = proc.stderr.decode("utf-8", "replace")
    assert proc.returncode == 0, err[-2000:]
    assert "validation:" not in err
    out = proc.stdout.decode().splitlines()
    assert len(out) == expected
    codes = {}
    for line in out:
        r = json.loads(line)
        assert "id" in r
        if "error" in r:
            assert set(r["error"]) == {"code", "message"} and r["error"]["message"]
            codes[r["error"]["code"]] = codes.get(r["error"]["code"], 0) + 1
        else:
            assert {"hits", "camera", "status", "mesh", "path"} & set(r), r
    assert "internal" not in codes, codes
    assert codes.get("parse_error", 0) > 300 and codes.get("bad_request", 0) > 100, codes
    last = json.loads(out[-1])
    assert last["id"] == "last" and last["status"] == "ok"
