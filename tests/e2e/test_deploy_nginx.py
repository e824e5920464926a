"""deploy/nginx/vkpick.conf in front of three `vkpick serve --listen` replicas (Debian's
nginx, started by the test under a temporary prefix on free loopback ports): four clients
send 2,000 mixed pick and cast requests while one replica is SIGKILLed a third of the way
through and started again at two thirds. A client retries 502/503 up to three times (as
docs/service.md says); every request must end with the CLI's answer. Then the clients go on
until the restarted replica has answered AFTER_RESTART picks and casts through nginx (its own
`info` counters say so): the proxy takes it back, within FAIL_TIMEOUT of the restart.

nginx's access log ($upstream_addr, $upstream_status) proves what the clients cannot see:
requests that nginx sent to the killed replica (refused or cut off) and then, within the
same client request, to another replica that answered 200. The ports are held by the test
for its whole run (SO_REUSEPORT sockets, bound and never listening: vkpick's httplib and
nginx's `reuseport` bind beside them), so the killed replica's port cannot be taken by
anything else before it starts again."""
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


class Replica(HttpServer):
    """vkpick serve --listen 127.0.0.1:PORT on a given port."""

    def __init__(self, port, args):
        Server.__init__(self, ["--listen", f"127.0.0.1:{port}", *args])
        self.token = None
        self.port = int(self.wait_stderr(r"listening on http://127\.0\.0\.1:(\d+)").group(1))


def held_ports(n):
    """n loopback ports, each held by a bound, never listening SO_REUSEPORT socket of this
    process until closed: the kernel gives them to no one else (no bind without
    SO_REUSEPORT by this user, no outgoing connection's port), while the replicas and nginx
    bind and listen on them beside it. Returns (ports, sockets)."""
    socks = []
    for _ in range(n):
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    return [s.getsockname()[1] for s in socks], socks


# One line per client request: nginx's status and every replica it tried, in order, with
# each one's status ("-" where it got none: refused or cut off).
ACCESS_FORMAT = '$status "$upstream_addr" "$upstream_status"'


def retries_absorbed(access_log, victim_port):
    """Client requests nginx answered 200 after trying the victim's port and then another
    replica, from the access log."""
    out = []
    for line in access_log.splitlines():
        m = re.match(r'(\d+) "([^"]*)" "([^"]*)"$', line)
        assert m, line
        status, addrs, statuses = int(m.group(1)), m.group(2).split(", "), m.group(3).split(", ")
        tried = [a.rsplit(":", 1)[-1] for a in addrs]
        if status == 200 and len(tried) > 1 and str(victim_port) in tried[:-1] and statuses[-1] == "200":
            out.append(line)
    return out


def nginx_config(prefix, listen, replicas):
    """deploy/nginx/vkpick.conf with this test's ports and FAIL_TIMEOUT, in a whole nginx.conf."""
    text = CONF.read_text()
    servers = re.findall(r"^\s*server 127\.0\.0\.1:\d+ .*;$", text, re.M)
    assert len(servers) == REPLICAS, servers
    for line, port in zip(servers, replicas):
        text = text.replace(line, re.sub(r"127\.0\.0\.1:\d+", f"127.0.0.1:{port}", line), 1)
    text, n = re.subn(r"listen 127\.0\.0\.1:\d+;", f"listen 127.0.0.1:{listen} reuseport;", text)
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
    log_format upstreams '{ACCESS_FORMAT}';
    access_log {prefix}/access.log upstreams;
{temp}
{text}
}}
"""


def start_nginx(prefix, listen, ports):
    """nginx with nginx_config under prefix, once it accepts connections."""
    prefix.mkdir()
    (prefix / "nginx.conf").write_text(nginx_config(prefix, listen, ports))
    proxy = subprocess.Popen([NGINX, "-p", str(prefix), "-e", str(prefix / "error.log"), "-c", str(prefix / "nginx.conf"),
                              "-g", "daemon off;"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 20
    while True:
        try:
            socket.create_connection(("127.0.0.1", listen), timeout=1).close()
            return proxy
        except OSError:
            assert proxy.poll() is None, proxy.stdout.read().decode()
            assert time.monotonic() < deadline, "nginx did not start listening"
            time.sleep(0.05)


def stop_nginx(proxy):
    proxy.send_signal(signal.SIGQUIT)
    try:
        proxy.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proxy.kill()
        proxy.wait(timeout=10)


needs_nginx = pytest.mark.skipif(not os.path.exists(NGINX), reason="nginx is not installed (scripts/setup installs it)")


class Clients:
    """The test's clients of nginx at `listen`: picks and casts whose answers are known,
    each retried on 502/503 up to TRIES times (docs/service.md), counted in counts."""

    def __init__(self, listen, picks, casts):
        self.listen, self.picks, self.casts = listen, picks, casts
        self.pixels = sorted(picks)
        self.lock = threading.Lock()
        self.counts = {"ok": 0, "lost": 0, "wrong": 0, "retried": 0}
        self.wrongs = []
        self.sent = 0
        self.enough = threading.Event()

    @staticmethod
    def _call(conn, path, body):
        try:
            conn.request("POST", path, body=json.dumps(body), headers={"Content-Type": "application/json"})
            resp = conn.getresponse()
            return resp.status, resp.read()
        except (OSError, http.client.HTTPException):
            conn.close()
            return None, b""

    def one(self, conn, rng, rid):
        """One pick or cast through nginx, retried on 502/503, counted."""
        if rng.random() < 0.5:
            chosen = [rng.choice(self.pixels) for _ in range(rng.randrange(1, 4))]
            path, body = "/v1/pick", {"id": rid, "pixels": [list(p) for p in chosen]}
            want = lambda r: r["hits"] == [self.picks[p] for p in chosen]  # noqa: E731
        else:
            ray, (t, prim) = rng.choice(self.casts)
            path, body = "/v1/cast", {"id": rid, "rays": [ray]}
            want = lambda r: cast_ok(r["hits"], (t, prim))  # noqa: E731
        for attempt in range(1 + TRIES):
            status, raw = self._call(conn, path, body)
            if status is not None and status not in (502, 503):
                break
            with self.lock:
                self.counts["retried"] += 1
            time.sleep(0.05 * (attempt + 1))
        with self.lock:
            if status != 200:
                self.counts["lost"] += 1
                self.wrongs.append((rid, status, raw[:200]))
                return
            r = json.loads(raw)
            if r["id"] == rid and want(r):
                self.counts["ok"] += 1
            else:
                self.counts["wrong"] += 1
                self.wrongs.append((rid, status, r))

    def _client(self, c, count, tag):
        rng = random.Random(f"{tag}{c}")
        conn = http.client.HTTPConnection("127.0.0.1", self.listen, timeout=30)
        i = 0
        while (i < count) if count is not None else not self.enough.is_set():
            with self.lock:
                self.sent += 1
            self.one(conn, rng, f"{tag}{c}-{i}")
            i += 1
        conn.close()

    def start(self, count=None, tag=""):
        """CLIENTS threads, each sending count requests (None: until enough is set)."""
        threads = [threading.Thread(target=self._client, args=(c, count, tag)) for c in range(CLIENTS)]
        for t in threads:
            t.start()
        return threads


def served(rep):
    """Picks and casts this replica has answered (its own info counters, which count every
    request it parsed; nothing but nginx sends it picks or casts)."""
    status, info, _ = rep.call("GET", "/v1/info", timeout=10)
    assert status == 200, (status, info)
    return info["counters"]["by_op"]["pick"] + info["counters"]["by_op"]["cast"]


def load_with_a_kill(clients, replicas, ports, args, victim):
    """TOTAL requests; the victim SIGKILLed a third of the way through and started again on
    its port at two thirds. Returns the seconds the load took."""
    start = time.monotonic()
    threads = clients.start(count=TOTAL // CLIENTS)
    killed = restarted = False
    while any(t.is_alive() for t in threads):
        with clients.lock:
            n = clients.sent
        if not killed and n >= TOTAL // 3:
            replicas[victim].proc.send_signal(signal.SIGKILL)
            replicas[victim].proc.wait(timeout=10)
            killed = True
        if killed and not restarted and n >= 2 * TOTAL // 3:
            replicas[victim] = Replica(ports[victim], args)
            restarted = True
        time.sleep(0.002)
    for t in threads:
        t.join(timeout=60)
    assert killed and restarted
    return time.monotonic() - start


def until_restarted_answers(clients, replica, elapsed):
    """The clients go on until nginx has sent the restarted replica AFTER_RESTART picks and
    casts (it takes it back FAIL_TIMEOUT after its last failure), or for as long as that may
    take from this machine's measured speed: FAIL_TIMEOUT plus a second of nginx's timers,
    then least_conn sends it about one request in REPLICAS; ten times the load's time per
    request for those. Returns (its answers, requests sent, seconds, seconds allowed)."""
    after_start = time.monotonic()
    with clients.lock:
        sent_before = clients.sent
    threads = clients.start(tag="after-")
    wait = FAIL_TIMEOUT + 1 + 10 * REPLICAS * AFTER_RESTART * elapsed / TOTAL
    try:
        while (answered := served(replica)) < AFTER_RESTART:
            if time.monotonic() - after_start > wait or not any(t.is_alive() for t in threads):
                break
            time.sleep(0.02)
    finally:
        clients.enough.set()
        for t in threads:
            t.join(timeout=60)
    with clients.lock:
        extra = clients.sent - sent_before
    return answered, extra, time.monotonic() - after_start, wait


@needs_nginx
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
    (listen, *ports), held = held_ports(1 + REPLICAS)
    replicas = [Replica(p, args) for p in ports]
    prefix = tmp_path / "nginx"
    proxy = start_nginx(prefix, listen, ports)
    victim = 1
    try:
        clients = Clients(listen, picks, casts)
        counts = clients.counts
        elapsed = load_with_a_kill(clients, replicas, ports, args, victim)
        assert counts["lost"] == 0 and counts["wrong"] == 0, clients.wrongs[:5]
        assert counts["ok"] == TOTAL
        in_load = served(replicas[victim])
        n_victim, extra, after, wait = until_restarted_answers(clients, replicas[victim], elapsed)
        print(f"\nnginx: {TOTAL} requests in {elapsed:.1f} s: lost {counts['lost']}, wrong {counts['wrong']}, "
              f"retried {counts['retried']}; then the restarted replica answered {n_victim} through nginx "
              f"({in_load} during the load) after {extra} more requests in {after:.1f} s")
        log = (prefix / "error.log").read_text()
        victim_at = f"127.0.0.1:{ports[victim]}"
        upstream_failures = [l for l in log.splitlines() if victim_at in l and re.search(
            r"connect\(\) failed|upstream prematurely closed|reset by peer|while reading", l)]
        absorbed = retries_absorbed((prefix / "access.log").read_text(), ports[victim])
        print(f"nginx: {len(upstream_failures)} upstream failures of the killed replica in its error log; "
              f"{len(absorbed)} requests it sent there and then answered 200 from another replica")
        # nginx did meet the killed replica (refused or cut off), and absorbed it: the same
        # client request went on to another replica, which answered.
        assert upstream_failures, f"nginx never failed to reach {victim_at}; its error log ends:\n{log[-2000:]}"
        assert absorbed, f"no request was retried from {victim_at} on another replica"
        assert counts["lost"] == 0 and counts["wrong"] == 0, clients.wrongs[:5]
        assert counts["ok"] == TOTAL + extra
        assert n_victim >= AFTER_RESTART, (
            f"the restarted replica answered only {n_victim} of {AFTER_RESTART} picks and casts through nginx "
            f"in {after:.1f} s after the load (allowed {wait:.1f} s; {extra} requests sent; "
            f"fail_timeout={FAIL_TIMEOUT}s): nginx did not take it back; its error log ends:\n{log[-2000:]}")
        # The restarted replica serves again, directly too.
        status, h, _ = replicas[victim].call("GET", "/v1/health")
        assert status == 200 and h["status"] == "ok", h
    finally:
        stop_nginx(proxy)
        for rep in replicas:
            if rep.proc.poll() is None:
                rep.signal(signal.SIGTERM)
        for sock in held:
            sock.close()
    for i, rep in enumerate(replicas):
        code = rep.wait()
        assert code == 0, (i, code, rep.stderr)


# Framings a proxy and its upstream could read differently (test_serve_http_framing.py sends
# them to the service directly), each followed by a request smuggled behind it, through
# deploy/nginx/vkpick.conf: nginx refuses each itself (RFC 9112 section 6.3), and neither
# it nor the smuggled request reaches a replica.
NGINX_REFUSES = [
    (["Transfer-Encoding: chunked", "Content-Length: 5"], "chunked", "HTTP/1.1", 400),
    (["Content-Length: 5", "Content-Length: 5"], "body", "HTTP/1.1", 400),
    (["Content-Length: 5", "Content-Length: 7"], "body", "HTTP/1.1", 400),
    (["Content-Length: 5, 5"], "body", "HTTP/1.1", 400),
    (["Content-Length: -1"], "body", "HTTP/1.1", 400),
    (["Content-Length: 18446744073709551616"], "body", "HTTP/1.1", 400),
    (["Content-Length: 99999999999"], "body", "HTTP/1.1", 413),  # client_max_body_size 8m
    (["Transfer-Encoding: gzip"], "chunked", "HTTP/1.1", 501),
    (["Transfer-Encoding: gzip, chunked"], "chunked", "HTTP/1.1", 501),
    (["Transfer-Encoding: chunked"], "chunked", "HTTP/1.0", 400),
    (["X-Long: " + "y" * 9000], "body", "HTTP/1.1", 400),
]


@needs_nginx
def test_nginx_refuses_ambiguous_framing_before_the_replica(write, tmp_path):
    import test_serve_http_framing as raw

    mesh, cam = write("square.obj", SQUARE_OBJ), write("cam.json", STATIC_CAMERA)
    (listen, port), held = held_ports(2)
    replica = Replica(port, ["--mesh", mesh, "--camera", cam])
    proxy = start_nginx(tmp_path / "nginx", listen, [port] * REPLICAS)
    try:
        def requests_seen():
            status, info, _ = replica.call("GET", "/v1/info", timeout=10)
            assert status == 200, info
            return info["counters"]["requests"]

        before = requests_seen()
        for headers, framing, version, status in NGINX_REFUSES:
            body = raw.chunked(raw.PICK) if framing == "chunked" else raw.PICK
            data = raw.request("POST", "/v1/pick", headers, body, version) + raw.SMUGGLED
            responses, _ = raw.exchange(listen, data, timeout=10)
            assert responses and responses[0][0] == status, (headers, version, [r[:2] for r in responses])
            # Whatever nginx did with the rest of the connection, the smuggled request never
            # came back as an answer of the replica.
            assert all(b'"counters"' not in b for _, _, b in responses), (headers, responses)
        # Nothing of them reached the replica: only this test's own info calls.
        assert requests_seen() == before + 1
        # A chunked body is framed by nginx for the replica, and answered.
        responses, _ = raw.exchange(listen, raw.request("POST", "/v1/pick", [
            "Transfer-Encoding: chunked", "Content-Type: application/json", "Connection: close"],
            raw.chunked(raw.PICK)), timeout=20)
        assert [st for st, _, _ in responses] == [200], responses
        assert json.loads(responses[0][2])["hits"][0]["hit"], responses
    finally:
        stop_nginx(proxy)
        replica.signal(signal.SIGTERM)
        for sock in held:
            sock.close()
    assert replica.wait() == 0, replica.stderr
