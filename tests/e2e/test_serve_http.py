"""`vkpick serve --listen` (HTTP/1.1 on 127.0.0.1): every route and every error, the token,
the loopback checks, the connection limit, signals and device failures."""
import json
import signal
import socket
import threading
import time

import pytest

from conftest import SQUARE_OBJ, STATIC_CAMERA
from npy_support import load_hits
from serve_support import HttpServer
from test_serve_stdio import ROOM_PIXELS, pick_lines

TOKEN = "s3cret-token-0123456789"


@pytest.fixture
def square(write):
    return write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)


def test_routes(vk, write, tmp_path):
    root = tmp_path / "out"
    root.mkdir()
    with HttpServer(["--mesh", "builtin:room", "--out-root", root]) as s:
        status, r, headers = s.call("POST", "/v1/pick", {"id": 7, "time": 2, "pixels": ROOM_PIXELS})
        assert status == 200 and r["id"] == 7 and headers["Content-Type"] == "application/json"
        assert r["hits"] == pick_lines(vk, "builtin:room", ROOM_PIXELS, time=2)
        # "op" may be given when it matches the route.
        status, r, _ = s.call("POST", "/v1/pick", {"op": "pick", "pixels": [[1, 1]]})
        assert status == 200 and len(r["hits"]) == 1
        status, r, _ = s.call("POST", "/v1/cast", {"id": "c", "rays": [[0, 1, 4, 0, 0, -1]]})
        assert status == 200 and r["id"] == "c" and r["hits"][0]["hit"]
        # PUT /v1/camera takes a camera file as the body, or {"camera": ...} with an id.
        cam = {"eye": [0, 1.5, 3], "at": [0, 1, 0], "width": 64, "height": 48, "fovy_deg": 60, "near": 0.1,
               "far": 100}
        status, r, _ = s.call("PUT", "/v1/camera", cam)
        assert status == 200 and r["camera"]["width"] == 64
        status, r, _ = s.call("PUT", "/v1/camera", {"id": 3, "camera": cam})
        assert status == 200 and r["id"] == 3
        cam_file = write("cam.json", cam)
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [[32, 24], [0, 47]]})
        assert r["hits"] == pick_lines(vk, "builtin:room", [[32, 24], [0, 47]], camera=cam_file)
        status, r, _ = s.call("POST", "/v1/frame", {"id": "f", "path": "f.npy"})
        assert status == 200 and r["shape"] == [48, 64]
        shape, hits = load_hits(root / "f.npy")
        assert shape == (48, 64) and r["hits"] == sum(h[1] >= 0 for h in hits)
        status, r, _ = s.call("GET", "/v1/info")
        assert status == 200 and r["mesh"]["source"] == "builtin:room" and r["camera"]["width"] == 64
        assert r["counters"]["by_op"]["pick"] == 3
        status, r, _ = s.call("GET", "/v1/health")
        assert status == 200 and r["status"] == "ok"
        assert s.stop() == 0


def expect_error(s, method, path, body, status, code, **kw):
    got, r, headers = s.call(method, path, body, **kw)
    assert (got, r["error"]["code"]) == (status, code), r
    assert r["error"]["message"]
    return r, headers


def test_camera_with_a_repeated_key_is_refused(square):
    # PUT /v1/camera, with a bare camera file or {"camera": ...}, refuses a key given twice
    # as a camera file does; the camera in use does not change.
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam]) as s:
        repeated = json.dumps(STATIC_CAMERA)[:-1] + ', "width": 20}'
        for body in (repeated, '{"camera": ' + repeated + "}"):
            r, _ = expect_error(s, "PUT", "/v1/camera", body, 400, "bad_request")
            assert 'duplicate key "width"' in r["error"]["message"]
        status, r, _ = s.call("GET", "/v1/info")
        assert status == 200 and r["camera"]["width"] == STATIC_CAMERA["width"]


def test_errors(square):
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam, "--max-rays", "8", "--max-request-bytes", "4096"]) as s:
        expect_error(s, "POST", "/v1/pick", b"{nope", 400, "parse_error")
        expect_error(s, "POST", "/v1/pick", b'{"pixels": [[1, NaN]]}', 400, "parse_error")
        expect_error(s, "POST", "/v1/pick", {"pixels": [[1.5, 1]]}, 400, "bad_request")
        expect_error(s, "POST", "/v1/pick", {"pixel": [[1, 1]]}, 400, "bad_request")
        expect_error(s, "POST", "/v1/pick", {"op": "cast", "pixels": [[1, 1]]}, 400, "bad_request")
        r, _ = expect_error(s, "POST", "/v1/pick", {"id": 5, "pixels": [[100, 1]]}, 400, "out_of_viewport")
        assert r["id"] == 5
        expect_error(s, "POST", "/v1/pick", {"pixels": [[1, 1]] * 9}, 413, "too_large")
        expect_error(s, "POST", "/v1/cast", {"rays": [[0, 0, 0, 0, 0, 0]]}, 400, "bad_request")
        expect_error(s, "POST", "/v1/pick", b"x" * 5000, 413, "too_large")
        expect_error(s, "POST", "/v1/frame", {"path": "x.npy"}, 403, "forbidden")
        expect_error(s, "PUT", "/v1/camera", {"eye": [0, 0, 0]}, 400, "bad_request")
        expect_error(s, "GET", "/v1/teleport", None, 404, "not_found")
        expect_error(s, "GET", "/index.htm", None, 404, "not_found")  # "/" is the viewer page
        _, headers = expect_error(s, "GET", "/v1/pick", None, 405, "method_not_allowed")
        assert headers["Allow"] == "POST"
        expect_error(s, "DELETE", "/v1/camera", None, 405, "method_not_allowed")
        expect_error(s, "POST", "/v1/health", None, 405, "method_not_allowed")
        # Without a token, shutdown over HTTP is refused.
        expect_error(s, "POST", "/v1/shutdown", None, 403, "forbidden")
        # A browser tricked by DNS rebinding, or a cross-site page, is refused.
        expect_error(s, "POST", "/v1/pick", {"pixels": [[1, 1]]}, 403, "forbidden",
                     headers={"Host": "evil.example:80"})
        expect_error(s, "POST", "/v1/pick", {"pixels": [[1, 1]]}, 403, "forbidden",
                     headers={"Origin": "http://evil.example"})
        status, _, _ = s.call("POST", "/v1/pick", {"pixels": [[1, 1]]}, headers={"Origin": "http://localhost:3000"})
        assert status == 200
        # Malformed HTTP gets an answer, not a hang.
        with socket.create_connection(("127.0.0.1", s.port), timeout=10) as c:
            c.sendall(b"GARBAGE\r\n\r\n")
            assert c.recv(4096).startswith(b"HTTP/1.1 400")
        status, r, _ = s.call("GET", "/v1/info")
        errors = r["counters"]["errors"]
        assert errors["forbidden"] == 4 and errors["method_not_allowed"] == 3 and errors["too_large"] == 2
        status, r, _ = s.call("GET", "/v1/health")
        assert status == 200 and r["status"] == "ok"
        assert s.stop() == 0


def test_token(square):
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam], token=TOKEN) as s:
        for auth in (None, "Bearer wrong", "Bearer " + TOKEN[:-1], "Bearer " + TOKEN + "x", TOKEN, "Basic " + TOKEN):
            headers = {"Authorization": auth} if auth else {}
            _, h = expect_error(s, "GET", "/v1/health", None, 401, "unauthorized", token=False, headers=headers)
            assert h["WWW-Authenticate"] == "Bearer"
        expect_error(s, "POST", "/v1/shutdown", None, 401, "unauthorized", token=False)
        status, r, _ = s.call("POST", "/v1/pick", {"pixels": [[50, 50]]})
        assert status == 200 and r["hits"][0]["hit"]
        # With the token, shutdown over HTTP stops the service cleanly.
        status, r, _ = s.call("POST", "/v1/shutdown", {"id": "bye"})
        assert status == 200 and r == {"id": "bye", "shutting_down": True}
        assert s.wait() == 0


def test_token_file(square, write):
    mesh, cam = square
    token_file = write("token", TOKEN + "\n")
    with HttpServer(["--mesh", mesh, "--camera", cam, "--token-file", token_file]) as s:
        expect_error(s, "GET", "/v1/health", None, 401, "unauthorized")
        s.token = TOKEN
        assert s.call("GET", "/v1/health")[0] == 200
        assert s.stop() == 0


def test_connection_limit(square):
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam, "--max-connections", "2"]) as s:
        held = [socket.create_connection(("127.0.0.1", s.port), timeout=10) for _ in range(2)]
        # The listener accepts connections in the order they were made, and each takes its
        # slot as it is accepted: the two held ones (waiting for their request line) have
        # both slots by the time this third one is accepted, so it is refused.
        r, headers = expect_error(s, "GET", "/v1/health", None, 503, "overloaded")
        assert headers.get("Retry-After") == "1" and "--max-connections" in r["error"]["message"]
        for c in held:
            c.close()
        # Once their workers see them closed the slots are free: the service answers its
        # counters again, and they count the refusal (and any poll refused meanwhile).
        counters = s.wait_for_counters(lambda c: c["errors"].get("overloaded", 0) >= 1,
                                       while_overloaded=True)
        assert counters["by_op"]["health"] == 0, counters  # the refused request was not served
        # The slot of the poll's own connection is freed when its worker sees it closed, so
        # a health request right after may still find both taken: it is answered 200 once a
        # slot is free again, and the service counts it.
        deadline = time.monotonic() + 30
        while (answer := s.call("GET", "/v1/health"))[0] != 200:
            assert answer[0] == 503 and answer[1]["error"]["code"] == "overloaded", answer
            assert time.monotonic() < deadline, "the connection slots were never freed"
            time.sleep(0.005)
        assert s.stop() == 0


def test_queue_limit(square):
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam, "--max-pending", "1", "--batch-window-us", "0"],
                    env={"VKPICK_FAULT": "slow@300"}) as s:
        results = []

        def one():
            results.append(s.call("POST", "/v1/pick", {"pixels": [[50, 50]]})[:2])

        threads = [threading.Thread(target=one) for _ in range(6)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=60)
        codes = sorted(st for st, _ in results)
        assert len(results) == 6 and codes[0] == 200 and 429 in codes, codes
        for st, r in results:
            if st == 429:
                assert r["error"]["code"] == "too_many_requests"
        assert s.stop() == 0


def test_sigterm_while_busy_answers_in_flight(square):
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam, "--batch-window-us", "0"],
                    env={"VKPICK_FAULT": "slow@200"}) as s:
        results = []

        def one(i):
            results.append(s.call("POST", "/v1/pick", {"id": i, "pixels": [[50, 50]]})[:2])

        threads = [threading.Thread(target=one, args=(i,)) for i in range(4)]
        for t in threads:
            t.start()
        s.wait_for_counters(lambda c: c["by_op"]["pick"] == 4)  # all four are in flight
        s.signal(signal.SIGTERM)
        for t in threads:
            t.join(timeout=60)
        assert s.wait() == 0
        assert sorted(r["id"] for _, r in results) == [0, 1, 2, 3]
        assert all(st == 200 and r["hits"][0]["hit"] for st, r in results), results
        # Stopped accepting.
        with pytest.raises(OSError):
            socket.create_connection(("127.0.0.1", s.port), timeout=5)


def test_device_lost_in_health(square):
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam], env={"VKPICK_FAULT": "device_lost@1"}) as s:
        expect_error(s, "POST", "/v1/pick", {"pixels": [[50, 50]]}, 503, "device_lost")
        status, r, _ = s.call("GET", "/v1/health")
        assert status == 503 and r["status"] in ("recovering", "device_lost"), r
        # Queued while recovering; answered device_lost when recovery gives up.
        expect_error(s, "POST", "/v1/cast", {"rays": [[0, 0, 0, 0, 0, -1]]}, 503, "device_lost")
        assert s.wait() == 3  # recovery gave up (test_serve_recovery.py)


def test_timeout(square):
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam, "--request-timeout-ms", "100"],
                    env={"VKPICK_FAULT": "slow@3000"}) as s:
        expect_error(s, "POST", "/v1/pick", {"pixels": [[50, 50]]}, 503, "timeout")
        # Health answers even while the device is busy, and each answer is decided by its own
        # busy_s: `stalled` (503) once the dispatch has run past the 100 ms per-request time,
        # `ok` (200) before and after. The timed-out pick's dispatch sleeps 3 s: health must
        # say `stalled` while it runs, then `ok` once it is done.
        def health():
            status, r, _ = s.call("GET", "/v1/health")
            busy = r["device"]["busy_s"]
            if busy >= 0.1:
                assert (status, r["status"]) == (503, "stalled"), (status, r)
            else:
                assert (status, r["status"]) == (200, "ok"), (status, r)
            return r["status"]

        for wanted in ("stalled", "ok"):
            deadline = time.monotonic() + 30
            while health() != wanted:
                assert time.monotonic() < deadline, f"health never said {wanted}"
                time.sleep(0.02)
        assert s.stop() == 0


def test_keep_alive_connection_serves_many(square):
    mesh, cam = square
    with HttpServer(["--mesh", mesh, "--camera", cam]) as s:
        conn = s.connect()
        for i in range(50):
            status, r, _ = s.call("POST", "/v1/pick", {"id": i, "pixels": [[50, 50]]}, conn=conn)
            assert status == 200 and r["id"] == i
        conn.close()
        assert s.stop() == 0
