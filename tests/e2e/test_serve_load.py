"""A bounded load test of `vkpick serve` over HTTP on loopback: 8 concurrent clients x 500
requests, valid and invalid mixed, none lost, every answer correct, memory bounded (from
/proc), the service healthy afterwards and batching picks that arrive together."""
import json
import random
import threading
import time

from conftest import SANITIZED, SQUARE_OBJ, STATIC_CAMERA
from serve_support import HttpServer
from test_serve_stdio import pick_lines

CLIENTS = 8
REQUESTS = 500
MIB = 1024


def test_load(vk, write):
    mesh, cam = write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)
    rng = random.Random(7)
    pixels = sorted({(rng.randrange(30, 70), rng.randrange(30, 70)) for _ in range(64)})
    expected = {tuple(p): line for p, line in zip(pixels, pick_lines(vk, mesh, pixels, camera=cam))}
    assert sum(line["hit"] for line in expected.values()) > 10
    # Hand-computed casts: triangle 0 at t = 2.5 (|d| = 2), and a miss.
    rays = [([0.5, -0.5, 0, 0, 0, -2], 0, 2.5), ([0, 0, 0, 0, 0, 1], None, None)]

    with HttpServer(["--mesh", mesh, "--camera", cam]) as s:
        for _ in range(20):  # warm up, then measure memory from here
            assert s.call("POST", "/v1/pick", {"pixels": [[50, 50]]})[0] == 200
        rss0, hwm0 = s.rss_kib()
        peak = [rss0]
        stop = threading.Event()

        def sample():
            while not stop.is_set():
                peak[0] = max(peak[0], s.rss_kib()[0])
                time.sleep(0.05)

        failures, counts = [], {"ok": 0, "error": 0}
        lock = threading.Lock()

        def client(c):
            crng = random.Random(1000 + c)
            conn = s.connect(timeout=60)
            for i in range(REQUESTS):
                rid = f"{c}-{i}"
                k = crng.random()
                if k < 0.6:
                    chosen = [list(crng.choice(pixels)) for _ in range(crng.randrange(1, 4))]
                    status, r, _ = s.call("POST", "/v1/pick", {"id": rid, "pixels": chosen}, conn=conn)
                    ok = status == 200 and r["id"] == rid and r["hits"] == [expected[tuple(p)] for p in chosen]
                elif k < 0.75:
                    ray, tri, t = crng.choice(rays)
                    status, r, _ = s.call("POST", "/v1/cast", {"id": rid, "rays": [ray]}, conn=conn)
                    ok = status == 200 and r["id"] == rid and r["hits"][0]["triangle"] == tri and r["hits"][0]["t"] == t
                else:
                    body, want = crng.choice([
                        ({"id": rid, "pixels": [[100, 0]]}, (400, "out_of_viewport")),
                        (b'{"id": "x", "pixels": [[1, 1]', (400, "parse_error")),
                        ({"id": rid, "pixels": [[1, 1]], "typo": 1}, (400, "bad_request")),
                        ({"id": rid, "rays": [[0, 0, 0, 0, 0, 0]]}, (400, "bad_request")),
                    ])
                    path = "/v1/cast" if b"rays" in (body if isinstance(body, bytes) else json.dumps(body).encode()) \
                        else "/v1/pick"
                    status, r, _ = s.call("POST", path, body, conn=conn)
                    ok = (status, r["error"]["code"]) == want
                with lock:
                    counts["ok" if status == 200 else "error"] += 1
                    if not ok:
                        failures.append((rid, status, r))
            conn.close()

        sampler = threading.Thread(target=sample)
        sampler.start()
        start = time.monotonic()
        threads = [threading.Thread(target=client, args=(c,)) for c in range(CLIENTS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=240)
        elapsed = time.monotonic() - start
        stop.set()
        sampler.join()
        assert not any(t.is_alive() for t in threads), "clients did not finish"

        assert not failures, failures[:5]
        assert counts["ok"] + counts["error"] == CLIENTS * REQUESTS  # none lost
        rss1, hwm1 = s.rss_kib()
        # Memory stays bounded: the load adds little to the resident set and its peak.
        if not SANITIZED:
            assert peak[0] - rss0 < 150 * MIB, (rss0, peak[0])
            assert hwm1 - hwm0 < 150 * MIB, (hwm0, hwm1)

        status, h, _ = s.call("GET", "/v1/health")
        assert status == 200 and h["status"] == "ok"
        status, info, _ = s.call("GET", "/v1/info")
        c = info["counters"]
        assert c["requests"] >= CLIENTS * REQUESTS
        # Concurrent picks were batched: fewer batches than device requests.
        assert c["largest_batch"] >= 2 and c["batches"] < c["batched_requests"], c
        print(f"\nload: {CLIENTS * REQUESTS} requests in {elapsed:.1f} s "
              f"({CLIENTS * REQUESTS / elapsed:.0f}/s), rss {rss0 // 1024} -> peak {peak[0] // 1024} MiB, "
              f"batches {c['batches']} for {c['batched_requests']} requests")
        assert s.stop() == 0
