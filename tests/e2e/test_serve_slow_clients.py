"""Slow HTTP clients: headers sent byte by byte and then stalled, and a body that is never
finished, are cut off by the service's read timeout (5 s without a byte, docs/service.md
"Limits"; a connection that sends nothing after the keep-alive wait of 2 s) while other clients are served at their usual latency meanwhile."""
import json
import select
import socket
import threading
import time

from conftest import SQUARE_OBJ, STATIC_CAMERA
from serve_support import HttpServer
from test_serve_stdio import pick_lines

READ_TIMEOUT = 5.0  # the service's per-read timeout (http_transport.cpp)
KEEP_ALIVE = 2.0    # its wait for a connection's first (or next) request line


def baseline_latency(s, pixel, n=20):
    """The slowest of n picks on one connection before any slow client: how fast this
    machine answers while the test runs. The tests' time bounds scale with it, so a loaded machine that
    answers slowly gets wider windows and an idle one narrow ones."""
    conn = s.connect(timeout=30)
    worst = 0.0
    for _ in range(n):
        t0 = time.monotonic()
        status, _, _ = s.call("POST", "/v1/pick", {"pixels": [list(pixel)]}, conn=conn)
        assert status == 200
        worst = max(worst, time.monotonic() - t0)
    conn.close()
    return worst


def late_slack(base):
    """How late past its limit a cut-off may be seen: the poll's wake-up, the answer's
    write and the client's own scheduling, each about one request's time on this machine;
    at least 1.5 s."""
    return max(1.5, 20 * base)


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
        base = baseline_latency(s, pixel)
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
        # Other clients are served meanwhile, for as long as any slow client holds its
        # connection: each pick as fast as this machine answers (twenty times the slowest of
        # the baseline's), and never as slow as waiting for a slow client's cut-off.
        bound = min(READ_TIMEOUT / 2, max(1.0, 20 * base))
        served, worst = 0, 0.0
        conn = s.connect(timeout=10)
        give_up = time.monotonic() + READ_TIMEOUT * 4
        while any(t.is_alive() for t in threads) and time.monotonic() < give_up:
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
              f"{served} picks served meanwhile, slowest {worst * 1000:.0f} ms (bound {bound * 1000:.0f} ms, "
              f"baseline {base * 1000:.0f} ms)")
        for name, r in results.items():
            assert r["after"] is not None, f"{name}: the service never hung up"
            limit = KEEP_ALIVE if name == "silent" else READ_TIMEOUT
            # Never before the limit (less the client's own gap after its last byte).
            assert limit - 0.5 <= r["after"] <= limit + late_slack(base), (name, r, base)
            assert b" 200 " not in r["answer"], (name, r)
        # Picks went on through the slow clients' whole lifetime (the loop ran until the
        # last was cut off, about READ_TIMEOUT), each within the bound.
        assert served >= 10 and worst < bound, (served, worst, bound)
        assert s.stop() == 0


def read_until_closed(s):
    got = b""
    try:
        while True:
            data = s.recv(4096)
            if not data:
                return got
            got += data
    except ConnectionResetError:
        return got


def test_a_request_trickled_faster_than_the_read_timeout_meets_the_read_deadline(vk, write):
    """Each read waits at most 5 s, so a byte every 0.25 s never trips it; the whole request
    must still arrive within --read-deadline-ms of its first byte, wherever the trickle is
    (request line, headers, body), or it is answered 408 request_timeout and closed."""
    mesh, cam = write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)
    want = pick_lines(vk, mesh, [(50, 50)], camera=cam)
    deadline, gap = 2.0, 0.25
    body = b'{"pixels": [[50, 50]]}'
    request = (b"POST /v1/pick HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
               b"Content-Length: %d\r\n\r\n" % len(body)) + body
    where = {"request line": 4, "headers": 40, "body": len(request) - 16}
    with HttpServer(["--mesh", mesh, "--camera", cam, "--read-deadline-ms", str(int(deadline * 1000))]) as s:
        base = baseline_latency(s, (50, 50))
        results = {}

        def trickle(name, fast_part):
            # The first bytes at once, then one byte every `gap`, forever if let.
            c = socket.create_connection(("127.0.0.1", s.port), timeout=deadline * 5)
            t0 = time.monotonic()
            c.sendall(request[:fast_part])
            for i in range(fast_part, len(request)):
                # Wait out the gap unless the service answers first (sending on after it
                # closed would reset the connection and lose its answer).
                if select.select([c], [], [], gap)[0]:
                    results[name] = ("cut off", time.monotonic() - t0, read_until_closed(c))
                    break
                c.sendall(request[i:i + 1])
            else:
                results[name] = ("sent it all", time.monotonic() - t0, b"")
            c.close()

        threads = [threading.Thread(target=trickle, args=(n, k)) for n, k in where.items()]
        for t in threads:
            t.start()
        # Meanwhile a request a little slow but within the deadline is answered, and a
        # keep-alive connection's later requests each get a deadline of their own.
        c = socket.create_connection(("127.0.0.1", s.port), timeout=10)
        for _ in range(3):
            for i in range(0, len(request), 16):
                c.sendall(request[i:i + 16])
                time.sleep(deadline / 20)
            head, _, rest = c.recv(65536).partition(b"\r\n\r\n")
            assert head.startswith(b"HTTP/1.1 200"), head
        # Two requests in one write (pipelined): both answered, in order.
        c.sendall(request + request)
        got = b""
        while got.count(b"HTTP/1.1 200") < 2:
            data = c.recv(65536)
            assert data, got
            got += data
        c.close()
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [[50, 50]]})
        assert status == 200 and r["hits"] == want, (status, r)
        for t in threads:
            t.join(timeout=deadline * 6)
        assert not any(t.is_alive() for t in threads)
        print(f"\ntrickled requests: {({k: (v[0], round(v[1], 2)) for k, v in results.items()})}")
        for name, (what, after, answer) in results.items():
            assert what == "cut off", (name, what, after)
            # Cut off at the deadline (the trickle itself would take 4 to 30 s): never before
            # it (its clock starts after this one's), late by at most the machine's slack.
            assert deadline - 0.1 <= after <= deadline + late_slack(base), (name, after, base)
            assert answer.startswith(b"HTTP/1.1 408 "), (name, answer)
            err = json.loads(answer.partition(b"\r\n\r\n")[2])["error"]
            assert err["code"] == "request_timeout" and "--read-deadline-ms" in err["message"], (name, err)
        status, info, _ = s.call("GET", "/v1/info")
        assert info["counters"]["errors"]["request_timeout"] == 3, info["counters"]["errors"]
        assert s.stop() == 0
