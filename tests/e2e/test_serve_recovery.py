"""Recovery from a lost device (VKPICK_FAULT=device_lost_once@N / device_lost@N): under load
every answer is correct (against `vkpick pick` and `vkpick cast`) or a 503 device_lost with
Retry-After; health goes recovering, then ok; and a device that stays lost makes the service
give up with exit status 3."""
import random
import threading
import time

from conftest import SQUARE_OBJ, STATIC_CAMERA
from serve_support import HttpServer
from test_cast import cast, hits_of
from test_serve_stdio import pick_lines

CLIENTS = 4
REQUESTS = 120
EXIT_DEVICE_GONE = 3


def truth(vk, write, tmp_path):
    mesh, cam = write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)
    rng = random.Random(17)
    pixels = sorted({(rng.randrange(36, 64), rng.randrange(36, 64)) for _ in range(24)})
    picks = {p: line for p, line in zip(pixels, pick_lines(vk, mesh, pixels, camera=cam))}
    rays = [[rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), 0, 0, 0, -1] for _ in range(16)]
    r, out = cast(vk, mesh, rays, tmp_path)
    assert r.code == 0, r.err
    casts = [(ray, (t, prim)) for ray, (t, prim, _, _) in zip(rays, hits_of(out, len(rays)))]
    assert sum(line["hit"] for line in picks.values()) > 5 and any(p >= 0 for _, (_, p) in casts)
    return mesh, cam, picks, casts


def check(status, r, headers, rid, want):
    """'ok', 'lost' (an honest 503) or None (wrong)."""
    if status == 503:
        ok = r["error"]["code"] == "device_lost" and headers.get("Retry-After") == "1" and r["id"] == rid
        return "lost" if ok else None
    if status != 200 or r["id"] != rid:
        return None
    return "ok" if want(r["hits"]) else None


def cast_ok(hits, want):
    t, prim = want
    h = hits[0]
    return (h["triangle"] if h["hit"] else -1) == prim and (not h["hit"] or h["t"] == t)


def test_recovery_under_load(vk, write, tmp_path):
    mesh, cam, picks, casts = truth(vk, write, tmp_path)
    pixels = list(picks)
    with HttpServer(["--mesh", mesh, "--camera", cam, "--recovery-backoff-ms", "50"],
                    env={"VKPICK_FAULT": "device_lost_once@40"}) as s:
        seen, results, wrong = [], {"ok": 0, "lost": 0}, []
        lock = threading.Lock()
        done = threading.Event()

        def watch():
            while not done.is_set():
                status, h, _ = s.call("GET", "/v1/health", timeout=10)
                if not seen or seen[-1] != h["status"]:
                    seen.append(h["status"])
                assert (status == 200) == (h["status"] == "ok"), (status, h)
                time.sleep(0.002)

        def client(c):
            rng = random.Random(c)
            conn = s.connect(timeout=60)
            for i in range(REQUESTS):
                rid = f"{c}-{i}"
                if rng.random() < 0.6:
                    chosen = [rng.choice(pixels) for _ in range(rng.randrange(1, 4))]
                    got = s.call("POST", "/v1/pick", {"id": rid, "pixels": [list(p) for p in chosen]}, conn=conn)
                    verdict = check(*got, rid, lambda hits: hits == [picks[p] for p in chosen])
                else:
                    ray, want = rng.choice(casts)
                    got = s.call("POST", "/v1/cast", {"id": rid, "rays": [ray]}, conn=conn)
                    verdict = check(*got, rid, lambda hits: cast_ok(hits, want))
                with lock:
                    if verdict is None:
                        wrong.append((rid, got[0], got[1]))
                    else:
                        results[verdict] += 1
            conn.close()

        watcher = threading.Thread(target=watch, daemon=True)
        watcher.start()
        threads = [threading.Thread(target=client, args=(c,)) for c in range(CLIENTS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=120)
        assert not any(t.is_alive() for t in threads), "clients did not finish"
        done.set()
        watcher.join(timeout=20)
        print(f"\nrecovery: {results['ok']} correct, {results['lost']} device_lost (503), "
              f"{len(wrong)} wrong; health {seen}")
        assert not wrong, wrong[:5]
        assert results["ok"] + results["lost"] == CLIENTS * REQUESTS
        assert results["lost"] >= 1, "the injected loss answered no request device_lost"
        # Health ends ok. Whether a poll caught the service while it was recovering is a
        # race (a recovery is quick; the sanitized build answers polls slowly): the
        # recovery itself is counted below.
        assert seen[-1] == "ok", seen
        if "recovering" in seen:
            assert seen.index("recovering") < len(seen) - 1, seen
        status, h, _ = s.call("GET", "/v1/health")
        assert status == 200 and h["device"]["recoveries"] == 1 and not h["device"]["lost"], h
        # Later picks on the new device are right.
        chosen = pixels[:8]
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [list(p) for p in chosen]})
        assert status == 200 and r["hits"] == [picks[p] for p in chosen], r
        assert "recovered on" in s.stderr
        # The new device got the BVH the host kept: uploaded, not built again.
        status, info, _ = s.call("GET", "/v1/info")
        assert status == 200 and info["device"]["scene_build_ms"] == 0, info["device"]
        assert s.stop() == 0


def test_device_that_stays_lost_makes_the_service_exit(write):
    mesh, cam = write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)
    start = time.monotonic()
    with HttpServer(["--mesh", mesh, "--camera", cam, "--recovery-attempts", "3", "--recovery-backoff-ms", "20"],
                    env={"VKPICK_FAULT": "device_lost@1"}) as s:
        status, r, headers = s.call("POST", "/v1/pick", {"pixels": [[50, 50]]})
        assert (status, r["error"]["code"], headers.get("Retry-After")) == (503, "device_lost", "1"), r
        # Recovery is tried (its probe dispatch fails too), then the service gives up.
        code = s.wait(timeout=60)
        assert code == EXIT_DEVICE_GONE, (code, s.stderr)
        assert "recovery attempt 3 failed" in s.stderr and "gave up after 3" in s.stderr, s.stderr
        assert "recovery attempt 4" not in s.stderr
    assert time.monotonic() - start < 60
