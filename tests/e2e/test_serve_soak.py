"""A soak at full rate on stdio and HTTP at once, 60 s in CI (CI=true) and with
VKPICK_LONG=1 (scripts/test --long), 15 s otherwise and in the sanitized run (which checks
the same code for memory errors, not for speed): every answer equals the CLI's, 0 errors,
and resident memory, open file descriptors and threads of both servers are reported at
start and end and stay flat within the bounds below."""
import os
import random
import threading
import time

from conftest import SANITIZED, SQUARE_OBJ, STATIC_CAMERA
from serve_support import HttpServer, StdioServer
from test_serve_stdio import pick_lines

LONG = os.environ.get("VKPICK_LONG") == "1" or (os.environ.get("CI") == "true" and not SANITIZED)
SECONDS = 60 if LONG else 15
WARMUP = 2.0
HTTP_CLIENTS = 4
STDIO_PIPELINE = 32
RSS_GROWTH_KIB = 16 * 1024  # allocator and driver caches settle; a leak per request does not
FD_GROWTH = 2
THREAD_GROWTH = 0


def sample(server):
    pid = server.proc.pid
    rss, _ = server.rss_kib()
    fds = len(os.listdir(f"/proc/{pid}/fd"))
    with open(f"/proc/{pid}/status") as f:
        threads = next(int(line.split()[1]) for line in f if line.startswith("Threads:"))
    return {"rss_kib": rss, "fds": fds, "threads": threads}


def test_soak_stdio_and_http(vk, write):
    mesh, cam = write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)
    rng = random.Random(3)
    pixels = sorted({(rng.randrange(30, 70), rng.randrange(30, 70)) for _ in range(24)})
    picks = dict(zip(pixels, pick_lines(vk, mesh, pixels, camera=cam)))
    args = ["--mesh", mesh, "--camera", cam]
    with HttpServer(args) as h, StdioServer(args) as s:
        stop = threading.Event()
        lock = threading.Lock()
        counts = {"http": 0, "stdio": 0}
        errors = []

        def http_client(c):
            r = random.Random(c)
            conn = h.connect(timeout=30)
            i = 0
            while not stop.is_set():
                chosen = [r.choice(pixels) for _ in range(r.randrange(1, 4))]
                status, body, _ = h.call("POST", "/v1/pick", {"id": i, "pixels": [list(p) for p in chosen]},
                                         conn=conn)
                ok = status == 200 and body["id"] == i and body["hits"] == [picks[p] for p in chosen]
                with lock:
                    if ok:
                        counts["http"] += 1
                    elif len(errors) < 10:
                        errors.append(("http", status, body))
                i += 1
            conn.close()

        def stdio_client():
            r = random.Random(99)
            i = 0
            while not stop.is_set():
                sent = []
                for _ in range(STDIO_PIPELINE):
                    chosen = [r.choice(pixels) for _ in range(r.randrange(1, 4))]
                    s.send({"id": i, "op": "pick", "pixels": [list(p) for p in chosen]})
                    sent.append((i, chosen))
                    i += 1
                for rid, chosen in sent:
                    body = s.receive(timeout=30)
                    ok = body.get("id") == rid and body.get("hits") == [picks[p] for p in chosen]
                    with lock:
                        if ok:
                            counts["stdio"] += 1
                        elif len(errors) < 10:
                            errors.append(("stdio", body))

        threads = [threading.Thread(target=http_client, args=(c,)) for c in range(HTTP_CLIENTS)]
        threads.append(threading.Thread(target=stdio_client))
        for t in threads:
            t.start()
        time.sleep(WARMUP)
        start = {"http": sample(h), "stdio": sample(s)}
        t0 = time.monotonic()
        time.sleep(SECONDS)
        end = {"http": sample(h), "stdio": sample(s)}
        elapsed = time.monotonic() - t0
        stop.set()
        for t in threads:
            t.join(timeout=60)
        assert not any(t.is_alive() for t in threads), "clients did not finish"
        rate = {k: round(v / (elapsed + WARMUP)) for k, v in counts.items()}
        print(f"\nsoak {SECONDS} s: {counts} answers ({rate} per s), {len(errors)} errors")
        for k in start:
            print(f"  {k}: start {start[k]}, end {end[k]}")
        assert not errors, errors
        assert counts["http"] > 0 and counts["stdio"] > 0
        for k in start:
            # ASan's quarantine holds freed memory for a while, so resident memory grows
            # under the sanitizers whatever the service does: the bound holds for the normal
            # build (the main ctest run checks it); fds and threads are checked in both.
            if not SANITIZED:
                assert end[k]["rss_kib"] - start[k]["rss_kib"] <= RSS_GROWTH_KIB, (k, start[k], end[k])
            assert end[k]["fds"] - start[k]["fds"] <= FD_GROWTH, (k, start[k], end[k])
            assert end[k]["threads"] - start[k]["threads"] <= THREAD_GROWTH, (k, start[k], end[k])
        info = h.call("GET", "/v1/info")[1]["counters"]
        assert info["errors"] == {}, info
        assert h.stop() == 0
        assert s.close() == 0
