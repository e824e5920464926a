"""Slow HTTP clients: headers sent byte by byte and then stalled, and a body that is never
finished, are cut off by the service's read timeout (5 s without a byte, docs/service.md
"Limits"; a connection that sends nothing after the keep-alive wait of 2 s) while other clients are served at their usual latency meanwhile."""
import socket
import threading
import time

from conftest import SQUARE_OBJ, STATIC_CAMERA
from serve_support import HttpServer
from test_serve_stdio import pick_lines

READ_TIMEOUT = 5.0  # the service's per-read timeout (http_transport.cpp)
KEEP_ALIVE = 2.0    # its wait for a connection's first (or next) request line


def slow_client(port, chunks, gap, result):
    """Sends chunks gap seconds apart, then nothing; records when the service hung up
    (seconds after the last byte sent) and what it answered."""
    s = socket.create_connection(("127.0.0.1", port), timeout=READ_TIMEOUT * 3)
    try:
        for c in chunks:
            s.sendall(c)
            time.sleep(gap)
        last = time.monotonic() - gap
        got = b""
        try:
            while True:
                data = s.recv(4096)
                if not data:
                    break
                got += data
        except ConnectionResetError:
            pass
        result["after"] = time.monotonic() - last
        result["answer"] = got
    except socket.timeout:
        result["after"] = None
    finally:
        s.close()


def test_slow_headers_and_unfinished_bodies_are_cut_off(vk, write):
    mesh, cam = write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)
    pixel = (50, 50)
    want = pick_lines(vk, mesh, [pixel], camera=cam)
    head = b"POST /v1/pick HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
    body = b'{"pixels": [[50, 50]]}'
    with HttpServer(["--mesh", mesh, "--camera", cam, "--max-connections", "8"]) as s:
        slow = {
            # Headers trickled one byte at a time, then stalled before the blank line.
            "trickled_headers": ([bytes([b]) for b in head[:40]], 0.05),
            # Complete headers, half the body, then nothing.
            "unfinished_body": ([head + b"Content-Length: %d\r\n\r\n" % len(body), body[:10]], 0.2),
            # A connection that never sends a byte.
            "silent": ([b""], 0.0),
        }
        results = {name: {} for name in slow}
        threads = [threading.Thread(target=slow_client, args=(s.port, chunks, gap, results[name]))
                   for name, (chunks, gap) in slow.items()]
        for t in threads:
            t.start()
        # Other clients are served meanwhile, at once.
        served, worst = 0, 0.0
        conn = s.connect(timeout=10)
        deadline = time.monotonic() + READ_TIMEOUT + 1
        while time.monotonic() < deadline:
            t0 = time.monotonic()
            status, r, _ = s.call("POST", "/v1/pick", {"pixels": [list(pixel)]}, conn=conn)
            worst = max(worst, time.monotonic() - t0)
            assert status == 200 and r["hits"] == want, (status, r)
            served += 1
            time.sleep(0.02)
        conn.close()
        for t in threads:
            t.join(timeout=READ_TIMEOUT * 4)
        assert not any(t.is_alive() for t in threads)
        print(f"\nslow clients: cut off after {({k: round(v['after'], 2) for k, v in results.items()})} s; "
              f"{served} picks served meanwhile, slowest {worst * 1000:.0f} ms")
        for name, r in results.items():
            assert r["after"] is not None, f"{name}: the service never hung up"
            limit = KEEP_ALIVE if name == "silent" else READ_TIMEOUT
            assert limit - 0.5 <= r["after"] <= limit + 3, (name, r)
            assert b" 200 " not in r["answer"], (name, r)
        assert served >= 50 and worst < 1.0, (served, worst)
        assert s.stop() == 0
