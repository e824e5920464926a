"""Scene reload (PUT /v1/scene under --scene-root, and SIGHUP): under load every answer
equals the CLI's (`vkpick pick`, `vkpick cast`) for the mesh whose hash it reports and no
request is lost; a mesh that fails to load leaves the old scene serving; paths that leave
the root are refused."""
import os
import random
import signal
import threading
import time

import numpy as np

from conftest import SQUARE_OBJ, STATIC_CAMERA
from serve_support import HttpServer
from test_cast import cast, hits_of
from test_serve_stdio import pick_lines

TOKEN = "reload-test-token-0123456789"
CLIENTS = 4
REQUESTS = 100
SWAPS = 5

# A triangle nearer the camera than the square, over its lower left part only.
TRIANGLE_OBJ = """# triangle
o triangle
v -1.2 -1.2 -3
v 0.6 -1.2 -3
v -1.2 0.6 -3
f 1 2 3
"""

BROKEN_OBJ = """# refers to vertices it lacks
v 0 0 -1
f 1 2 3
"""


def truths(vk, tmp_path, root, meshes, cam):
    """{mesh name: (picks {pixel: line}, casts [(ray, (t, prim))])} from the CLI."""
    rng = random.Random(17)
    pixels = sorted({(rng.randrange(30, 70), rng.randrange(30, 70)) for _ in range(24)})
    rays = [[rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), 0, 0, 0, -1] for _ in range(12)]
    out = {}
    for name in meshes:
        mesh = root / name
        picks = dict(zip(pixels, pick_lines(vk, mesh, pixels, camera=cam)))
        r, hits = cast(vk, mesh, rays, tmp_path, name=f"rays_{name}.npy")
        assert r.code == 0, r.err
        casts = [(ray, (t, prim)) for ray, (t, prim, _, _) in zip(rays, hits_of(hits, len(rays)))]
        out[name] = (picks, casts)
    a, b = (out[n][0] for n in meshes)
    assert sum(a[p] != b[p] for p in pixels) >= 5, "the two meshes must answer differently"
    return pixels, out


def scene_root(tmp_path, write):
    root = tmp_path / "scenes"
    root.mkdir()
    (root / "square.obj").write_text(SQUARE_OBJ)
    (root / "triangle.obj").write_text(TRIANGLE_OBJ)
    (root / "broken.obj").write_text(BROKEN_OBJ)
    cam = write("cam.json", STATIC_CAMERA)
    return root, cam


def cast_ok(hits, want):
    t, prim = want
    h = hits[0]
    # The JSON t is the float32 written with the fewest digits that read back to it.
    return (h["triangle"] if h["hit"] else -1) == prim and (not h["hit"] or np.float32(h["t"]) == np.float32(t))


def test_reload_under_load(vk, write, tmp_path):
    root, cam = scene_root(tmp_path, write)
    pixels, truth = truths(vk, tmp_path, root, ["square.obj", "triangle.obj"], cam)
    with HttpServer(["--mesh", root / "square.obj", "--camera", cam, "--scene-root", root], token=TOKEN) as s:
        status, info, _ = s.call("GET", "/v1/info")
        assert status == 200 and info["mesh_hash"] == info["mesh"]["hash"], info
        by_hash = {info["mesh_hash"]: "square.obj"}
        lock = threading.Lock()
        results, wrong, seen = [], [], set()
        go = threading.Event()

        def client(c):
            rng = random.Random(c)
            conn = s.connect(timeout=60)
            go.wait(30)
            for i in range(REQUESTS):
                rid = f"{c}-{i}"
                if rng.random() < 0.6:
                    chosen = [rng.choice(pixels) for _ in range(rng.randrange(1, 4))]
                    status, r, _ = s.call("POST", "/v1/pick", {"id": rid, "pixels": [list(p) for p in chosen]},
                                          conn=conn)
                    ok = lambda name, r=r, chosen=chosen: r["hits"] == [truth[name][0][p] for p in chosen]  # noqa: E731
                else:
                    k = rng.randrange(len(truth["square.obj"][1]))
                    status, r, _ = s.call("POST", "/v1/cast", {"id": rid, "rays": [truth["square.obj"][1][k][0]]},
                                          conn=conn)
                    ok = lambda name, r=r, k=k: cast_ok(r["hits"], truth[name][1][k][1])  # noqa: E731
                # Checked once every swap is known (an answer may report a hash before
                # its PUT /v1/scene has returned here).
                with lock:
                    results.append((rid, status, r, ok))
            conn.close()

        threads = [threading.Thread(target=client, args=(c,)) for c in range(CLIENTS)]
        for t in threads:
            t.start()
        go.set()
        swaps = []
        answered = 0  # the answers the clients had when the last swap returned
        for k in range(SWAPS):
            name = "triangle.obj" if k % 2 == 0 else "square.obj"
            # Wait until the clients are well into their requests before each swap.
            s.wait_for_counters(lambda c, k=k: c["responses"] >= (k + 1) * CLIENTS * REQUESTS // (SWAPS + 2))
            # And until the last swap's mesh has answered: each client has one request in
            # flight at most, so of 2 * CLIENTS answers after a swap returned, CLIENTS at
            # least were asked after it (however long the swap took under load).
            deadline = time.monotonic() + 60
            while k and len(results) < min(CLIENTS * REQUESTS, answered + 2 * CLIENTS):
                assert time.monotonic() < deadline, "the clients stopped answering"
                time.sleep(0.005)
            status, r, _ = s.call("PUT", "/v1/scene", {"mesh": name})
            assert status == 200, r
            with lock:
                by_hash[r["mesh_hash"]] = name
                answered = len(results)
            swaps.append(name)
        for t in threads:
            t.join(timeout=120)
        assert not any(t.is_alive() for t in threads), "clients did not finish"
        for rid, status, r, ok in results:
            name = by_hash.get(r.get("mesh_hash")) if status == 200 else None
            if status != 200 or r["id"] != rid or name is None or not ok(name):
                wrong.append((rid, status, r))
            else:
                seen.add(name)
        answers = [len(results) - len(wrong)]
        print(f"\nreload: {answers[0]} correct, {len(wrong)} wrong or lost, {len(swaps)} swaps; meshes seen {seen}")
        assert not wrong, wrong[:5]
        assert answers[0] == CLIENTS * REQUESTS
        assert seen == {"square.obj", "triangle.obj"}, seen
        # After the last swap, the last mesh answers.
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [list(p) for p in pixels]})
        assert status == 200 and by_hash[r["mesh_hash"]] == swaps[-1], r
        assert r["hits"] == [truth[swaps[-1]][0][p] for p in pixels]
        status, info, _ = s.call("GET", "/v1/info")
        assert info["reloads"] == {"done": SWAPS, "failed": 0}, info
        assert s.stop() == 0


def test_failing_reload_keeps_the_old_scene(vk, write, tmp_path):
    root, cam = scene_root(tmp_path, write)
    pixels, truth = truths(vk, tmp_path, root, ["square.obj", "triangle.obj"], cam)
    with HttpServer(["--mesh", root / "square.obj", "--camera", cam, "--scene-root", root], token=TOKEN) as s:
        before = s.call("GET", "/v1/info")[1]["mesh_hash"]
        for body in ({"mesh": "broken.obj"}, {"mesh": "missing.obj"}, {"mesh": "triangle.obj", "camera": "nope.json"}):
            status, r, _ = s.call("PUT", "/v1/scene", body)
            assert status == 422 and r["error"]["code"] == "bad_scene", (body, status, r)
            assert r["error"]["message"], r
        s.wait_stderr(r"scene reload failed, the old scene serves on")
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [list(p) for p in pixels]})
        assert status == 200 and r["mesh_hash"] == before, r
        assert r["hits"] == [truth["square.obj"][0][p] for p in pixels]
        status, info, _ = s.call("GET", "/v1/info")
        assert info["reloads"] == {"done": 0, "failed": 3} and info["mesh_hash"] == before, info
        # A camera object with the mesh.
        other = dict(STATIC_CAMERA, width=60, height=50)
        status, r, _ = s.call("PUT", "/v1/scene", {"mesh": "triangle.obj", "camera": other})
        assert status == 200 and r["mesh_hash"] != before and r["camera"]["width"] == 60, r
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [[70, 20]]})
        assert status == 400 and r["error"]["code"] == "out_of_viewport", r
        assert s.stop() == 0


def test_reload_paths_stay_under_the_root(write, tmp_path):
    root, cam = scene_root(tmp_path, write)
    outside = write("outside.obj", SQUARE_OBJ)
    os.symlink(outside, root / "link.obj")
    (root / "sub").mkdir()
    with HttpServer(["--mesh", root / "square.obj", "--camera", cam, "--scene-root", root], token=TOKEN) as s:
        for mesh in (str(outside), "../outside.obj", "sub/../../outside.obj", "link.obj", ""):
            status, r, _ = s.call("PUT", "/v1/scene", {"mesh": mesh})
            assert status == 400 and r["error"]["code"] == "bad_path", (mesh, status, r)
        status, r, _ = s.call("PUT", "/v1/scene", {"mesh": "square.obj", "camera": "../cam.json"})
        assert status == 400 and r["error"]["code"] == "bad_path", r
        status, r, _ = s.call("PUT", "/v1/scene", {"mesh": "square.obj"}, token=False)
        assert status == 401, r
        status, r, _ = s.call("PUT", "/v1/scene", {"mesh": "square.obj", "extra": 1})
        assert status == 400 and r["error"]["code"] == "bad_request", r
        assert s.call("GET", "/v1/info")[1]["reloads"]["done"] == 0
        assert s.stop() == 0
    # Without --scene-root, and without a token, PUT /v1/scene is refused.
    with HttpServer(["--mesh", root / "square.obj", "--camera", cam], token=TOKEN) as s:
        status, r, _ = s.call("PUT", "/v1/scene", {"mesh": "square.obj"})
        assert status == 403 and "--scene-root" in r["error"]["message"], r
        assert s.stop() == 0
    with HttpServer(["--mesh", root / "square.obj", "--camera", cam, "--scene-root", root]) as s:
        status, r, _ = s.call("PUT", "/v1/scene", {"mesh": "square.obj"})
        assert status == 403 and "--token" in r["error"]["message"], r
        assert s.stop() == 0


def test_sighup_reloads_the_files_it_started_with(vk, write, tmp_path):
    root, cam = scene_root(tmp_path, write)
    pixels, truth = truths(vk, tmp_path, root, ["square.obj", "triangle.obj"], cam)
    live = write("live.obj", SQUARE_OBJ)
    with HttpServer(["--mesh", live, "--camera", cam]) as s:
        first = s.call("GET", "/v1/info")[1]["mesh_hash"]
        live.write_text(TRIANGLE_OBJ)
        s.signal(signal.SIGHUP)
        s.wait_stderr(r"scene reloaded", timeout=60)
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [list(p) for p in pixels]})
        assert status == 200 and r["mesh_hash"] != first, r
        assert r["hits"] == [truth["triangle.obj"][0][p] for p in pixels]
        second = r["mesh_hash"]
        live.write_text(BROKEN_OBJ)
        s.signal(signal.SIGHUP)
        s.wait_stderr(r"scene reload failed, the old scene serves on", timeout=60)
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [list(p) for p in pixels]})
        assert status == 200 and r["mesh_hash"] == second, r
        assert r["hits"] == [truth["triangle.obj"][0][p] for p in pixels]
        assert s.stop() == 0
