"""deploy/nginx/vkpick.conf in front of three `vkpick serve --listen` replicas (Debian's
nginx, started by the test under a temporary prefix on free loopback ports): four clients
send 2,000 mixed pick and cast requests while one replica is SIGKILLed a third of the way
through and started again at two thirds. A client retries 502/503 up to three times (as
docs/service.md says); every request must end with the CLI's answer. Then the clients go on
until the restarted replica has answered AFTER_RESTART picks and casts through nginx (its own
`info` counters say so): the proxy takes it back, within FAIL_TIMEOUT of the restart."""
import http.client
import json
import os
import pathlib
import random
import re
import shutil
import signal
import socket
import subprocess
import threading
import time

import pytest

from conftest import SQUARE_OBJ, STATIC_CAMERA
from serve_support import HttpServer, Server
from test_cast import cast, hits_of
from test_serve_reload import cast_ok
from test_serve_stdio import pick_lines

NGINX = shutil.which("nginx") or "/usr/sbin/nginx"
CONF = pathlib.Path(__file__).resolve().parents[2] / "deploy/nginx/vkpick.conf"
REPLICAS = 3
CLIENTS = 4
TOTAL = 2000
TRIES = 3  # a request is sent at most 1 + TRIES times
# The shipped fail_timeout (5 s) keeps a failed replica out longer than the whole load takes;
# the test's nginx uses 1 s (max_fails as shipped), so the restarted replica is tried again
# within about a second and the test stays short.
FAIL_TIMEOUT = 1
AFTER_RESTART = 100  # picks and casts the restarted replica must answer through nginx
AFTER_RESTART_WAIT = FAIL_TIMEOUT + 10  # seconds, from the end of the load


class Replica(HttpServer):
    """vkpick serve --listen 127.0.0.1:PORT on a given port."""

    def __init__(self, port, args):
        Server.__init__(self, ["--listen", f"127.0.0.1:{port}", *args])
        self.token = None
        self.port = int(self.wait_stderr(r"listening on http://127\.0\.0\.1:(\d+)").group(1))


def free_ports(n):
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def nginx_config(prefix, listen, replicas):
    """deploy/nginx/vkpick.conf with this test's ports and FAIL_TIMEOUT, in a whole nginx.conf."""
    text = CONF.read_text()
    servers = re.findall(r"^\s*server 127\.0\.0\.1:\d+ .*;$", text, re.M)
    assert len(servers) == REPLICAS, servers
    for line, port in zip(servers, replicas):
        text = text.replace(line, re.sub(r"127\.0\.0\.1:\d+", f"127.0.0.1:{port}", line), 1)
    text, n = re.subn(r"listen 127\.0\.0\.1:\d+;", f"listen 127.0.0.1:{listen};", text)
    assert n == 1
    text, n = re.subn(r"(?m)^(\s*server 127\.0\.0\.1:\d+ .*)fail_timeout=\d+s",
                      rf"\g<1>fail_timeout={FAIL_TIMEOUT}s", text)
    assert n == REPLICAS, "every server line of deploy/nginx/vkpick.conf has a fail_timeout"
    temp = "\n".join(f"    {k}_temp_path {prefix}/{k};" for k in ("client_body", "proxy", "fastcgi", "uwsgi", "scgi"))
    return f"""pid {prefix}/nginx.pid;
error_log {prefix}/error.log warn;
worker_processes 1;
events {{ worker_connections 256; }}
http {{
    access_log off;
{temp}
{text}
}}
"""


@pytest.mark.skipif(not os.path.exists(NGINX), reason="nginx is not installed (scripts/setup installs it)")
def test_nginx_in_front_of_three_replicas_one_killed(vk, write, tmp_path):
    mesh, cam = write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)
    rng = random.Random(7)
    pixels = sorted({(rng.randrange(30, 70), rng.randrange(30, 70)) for _ in range(24)})
    picks = dict(zip(pixels, pick_lines(vk, mesh, pixels, camera=cam)))
    rays = [[rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), 0, 0, 0, -1] for _ in range(16)]
    r, out = cast(vk, mesh, rays, tmp_path)
    assert r.code == 0, r.err
    casts = [(ray, (t, prim)) for ray, (t, prim, _, _) in zip(rays, hits_of(out, len(rays)))]

    args = ["--mesh", mesh, "--camera", cam]
    listen, *ports = free_ports(1 + REPLICAS)
    replicas = [Replica(p, args) for p in ports]
    prefix = tmp_path / "nginx"
    prefix.mkdir()
    (prefix / "nginx.conf").write_text(nginx_config(prefix, listen, ports))
    proxy = subprocess.Popen([NGINX, "-p", str(prefix), "-e", str(prefix / "error.log"), "-c", str(prefix / "nginx.conf"),
                              "-g", "daemon off;"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 20
        while True:
            try:
                socket.create_connection(("127.0.0.1", listen), timeout=1).close()
                break
            except OSError:
                assert proxy.poll() is None, proxy.stdout.read().decode()
                assert time.monotonic() < deadline, "nginx did not start listening"
                time.sleep(0.05)

        lock = threading.Lock()
        counts = {"ok": 0, "lost": 0, "wrong": 0, "retried": 0}
        wrongs = []
        sent = [0]
        killed, restarted, enough = threading.Event(), threading.Event(), threading.Event()

        def call(conn, path, body):
            try:
                conn.request("POST", path, body=json.dumps(body), headers={"Content-Type": "application/json"})
                resp = conn.getresponse()
                return resp.status, resp.read()
            except (OSError, http.client.HTTPException):
                conn.close()
                return None, b""

        def one(conn, rng, rid):
            """One pick or cast through nginx, retried on 502/503, counted in counts."""
            if rng.random() < 0.5:
                chosen = [rng.choice(pixels) for _ in range(rng.randrange(1, 4))]
                path, body = "/v1/pick", {"id": rid, "pixels": [list(p) for p in chosen]}
                want = lambda r: r["hits"] == [picks[p] for p in chosen]  # noqa: E731
            else:
                ray, (t, prim) = rng.choice(casts)
                path, body = "/v1/cast", {"id": rid, "rays": [ray]}
                want = lambda r: cast_ok(r["hits"], (t, prim))  # noqa: E731
            for attempt in range(1 + TRIES):
                status, raw = call(conn, path, body)
                if status in (200,) or (status is not None and status not in (502, 503)):
                    break
                with lock:
                    counts["retried"] += 1
                time.sleep(0.05 * (attempt + 1))
            with lock:
                if status != 200:
                    counts["lost"] += 1
                    wrongs.append((rid, status, raw[:200]))
                    return
                r = json.loads(raw)
                if r["id"] == rid and want(r):
                    counts["ok"] += 1
                else:
                    counts["wrong"] += 1
                    wrongs.append((rid, status, r))

        def client(c):
            rng = random.Random(c)
            conn = http.client.HTTPConnection("127.0.0.1", listen, timeout=30)
            for i in range(TOTAL // CLIENTS):
                with lock:
                    sent[0] += 1
                one(conn, rng, f"{c}-{i}")
            conn.close()

        def client_after(c):
            """After the load: on until the restarted replica has answered enough."""
            rng = random.Random(100 + c)
            conn = http.client.HTTPConnection("127.0.0.1", listen, timeout=30)
            i = 0
            while not enough.is_set():
                with lock:
                    sent[0] += 1
                one(conn, rng, f"after-{c}-{i}")
                i += 1
            conn.close()

        def served(rep):
            """Picks and casts this replica has answered (its own info counters, which
            count every request it parsed; nothing but nginx sends it picks or casts)."""
            status, info, _ = rep.call("GET", "/v1/info", timeout=10)
            assert status == 200, (status, info)
            return info["counters"]["by_op"]["pick"] + info["counters"]["by_op"]["cast"]

        start = time.monotonic()
        threads = [threading.Thread(target=client, args=(c,)) for c in range(CLIENTS)]
        for t in threads:
            t.start()
        victim = 1
        while any(t.is_alive() for t in threads):
            with lock:
                n = sent[0]
            if not killed.is_set() and n >= TOTAL // 3:
                replicas[victim].proc.send_signal(signal.SIGKILL)
                replicas[victim].proc.wait(timeout=10)
                killed.set()
            if killed.is_set() and not restarted.is_set() and n >= 2 * TOTAL // 3:
                replicas[victim] = Replica(ports[victim], args)
                restarted.set()
            time.sleep(0.002)
        for t in threads:
            t.join(timeout=60)
        elapsed = time.monotonic() - start
        assert killed.is_set() and restarted.is_set()
        assert counts["lost"] == 0 and counts["wrong"] == 0, wrongs[:5]
        assert counts["ok"] == TOTAL
        ok_in_load = counts["ok"]
        in_load = served(replicas[victim])

        # After the load: the clients go on until nginx has sent the restarted replica
        # AFTER_RESTART picks and casts (it takes it back FAIL_TIMEOUT after its last failure).
        after_start = time.monotonic()
        with lock:
            sent_before = sent[0]
        threads = [threading.Thread(target=client_after, args=(c,)) for c in range(CLIENTS)]
        for t in threads:
            t.start()
        try:
            while (n_victim := served(replicas[victim])) < AFTER_RESTART:
                if time.monotonic() - after_start > AFTER_RESTART_WAIT or not any(t.is_alive() for t in threads):
                    break
                time.sleep(0.02)
        finally:
            enough.set()
            for t in threads:
                t.join(timeout=60)
        after = time.monotonic() - after_start
        with lock:
            extra = sent[0] - sent_before
        print(f"\nnginx: {TOTAL} requests in {elapsed:.1f} s: {ok_in_load} correct, lost {counts['lost']}, "
              f"wrong {counts['wrong']}, retried {counts['retried']}; then the restarted replica answered "
              f"{n_victim} through nginx ({in_load} during the load) after {extra} more requests in {after:.1f} s")
        log = (prefix / "error.log").read_text()
        upstream_failures = len(re.findall(r"connect\(\) failed|upstream prematurely closed|while reading", log))
        print(f"nginx: {upstream_failures} upstream failures in its error log (the killed replica)")
        assert counts["lost"] == 0 and counts["wrong"] == 0, wrongs[:5]
        assert ok_in_load == TOTAL and counts["ok"] == TOTAL + extra
        assert n_victim >= AFTER_RESTART, (
            f"the restarted replica answered only {n_victim} of {AFTER_RESTART} picks and casts through nginx "
            f"in {after:.1f} s after the load ({extra} requests sent; fail_timeout={FAIL_TIMEOUT}s): nginx did not "
            f"take it back; its error log ends:\n{log[-2000:]}")
        # The restarted replica serves again, directly too.
        status, h, _ = replicas[victim].call("GET", "/v1/health")
        assert status == 200 and h["status"] == "ok", h
    finally:
        proxy.send_signal(signal.SIGQUIT)
        try:
            proxy.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proxy.kill()
            proxy.wait(timeout=10)
        for rep in replicas:
            if rep.proc.poll() is None:
                rep.signal(signal.SIGTERM)
    for i, rep in enumerate(replicas):
        code = rep.wait()
        assert code == 0, (i, code, rep.stderr)
