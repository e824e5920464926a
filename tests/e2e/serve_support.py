"""Clients for `vkpick serve` in the tests: a JSON Lines client over stdio and an HTTP
client on loopback. Every server is stopped by the test itself with bounded timeouts, and
any "validation:" line on its stderr fails the test."""
import http.client
import json
import os
import queue
import re
import signal
import subprocess
import threading
import time

from conftest import VKPICK

START_TIMEOUT = 120  # lavapipe start-up and shader compilation under validation layers
STOP_TIMEOUT = 60


class _Lines:
    """Reads a pipe's lines on a thread into a queue (so reads can time out)."""

    def __init__(self, pipe, keep=None):
        self.queue = queue.Queue()
        self.keep = keep
        self.thread = threading.Thread(target=self._run, args=(pipe,), daemon=True)
        self.thread.start()

    def _run(self, pipe):
        for line in iter(pipe.readline, b""):
            if self.keep is not None:
                self.keep.append(line.decode("utf-8", "replace"))
            self.queue.put(line)
        self.queue.put(None)

    def get(self, timeout):
        return self.queue.get(timeout=timeout)


class Server:
    """Common: process, stderr collection, stop and checks."""

    def __init__(self, args, env=None):
        full_env = dict(os.environ)
        if env:
            full_env.update(env)
        self.stderr_lines = []
        self.proc = subprocess.Popen([VKPICK, "serve", *map(str, args)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=full_env)
        self.err = _Lines(self.proc.stderr, keep=self.stderr_lines)

    @property
    def stderr(self):
        return "".join(self.stderr_lines)

    def wait_stderr(self, pattern, timeout=START_TIMEOUT):
        """Waits for a stderr line matching pattern; returns the match."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.err.get(timeout=max(0.01, deadline - time.monotonic()))
            except queue.Empty:
                break
            if line is None:
                break
            m = re.search(pattern, line.decode("utf-8", "replace"))
            if m:
                return m
        raise AssertionError(f"no stderr line matching {pattern!r}; stderr:\n{self.stderr}")

    def wait(self, timeout=STOP_TIMEOUT):
        try:
            code = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(f"vkpick serve did not stop within {timeout} s; stderr:\n{self.stderr}")
        self.err.thread.join(timeout=10)
        assert "validation:" not in self.stderr, self.stderr
        return code

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)

    def signal(self, sig=signal.SIGTERM):
        self.proc.send_signal(sig)

    def rss_kib(self):
        """VmRSS and VmHWM of the server in KiB, from /proc."""
        out = {}
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith(("VmRSS:", "VmHWM:")):
                    key, value = line.split(":")
                    out[key] = int(value.split()[0])
        return out["VmRSS"], out["VmHWM"]


class StdioServer(Server):
    """vkpick serve over stdin/stdout."""

    def __init__(self, args, env=None):
        super().__init__(args, env)
        self.out = _Lines(self.proc.stdout)
        self.wait_stderr(r"ready: JSON Lines")

    def send(self, request):
        line = request if isinstance(request, (bytes, str)) else json.dumps(request)
        if isinstance(line, str):
            line = line.encode()
        self.proc.stdin.write(line + b"\n")
        self.proc.stdin.flush()

    def receive(self, timeout=60):
        try:
            line = self.out.get(timeout=timeout)
        except queue.Empty:
            raise AssertionError(f"no response within {timeout} s; stderr:\n{self.stderr}")
        assert line is not None, f"stdout closed; stderr:\n{self.stderr}"
        return json.loads(line)

    def request(self, request, timeout=60):
        self.send(request)
        return self.receive(timeout)

    def close(self, timeout=STOP_TIMEOUT):
        """Ends the input and waits for exit; returns the exit code."""
        if not self.proc.stdin.closed:
            self.proc.stdin.close()
        return self.wait(timeout)

    def remaining(self, timeout=10):
        """Every response line left after the process ended."""
        lines = []
        while True:
            line = self.out.get(timeout=timeout)
            if line is None:
                return lines
            lines.append(json.loads(line))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.kill()


class HttpServer(Server):
    """vkpick serve --listen 127.0.0.1:0 (a free port chosen by the kernel)."""

    def __init__(self, args, env=None, token=None):
        args = ["--listen", "127.0.0.1:0", *args]
        if token:
            args += ["--token", token]
        super().__init__(args, env)
        self.token = token
        self.port = int(self.wait_stderr(r"listening on http://127\.0\.0\.1:(\d+)").group(1))

    def connect(self, timeout=60):
        return http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)

    def wait_for_counters(self, predicate, timeout=60, while_overloaded=False):
        """Polls GET /v1/info (answered without the device) until predicate(counters) holds;
        returns the counters. For tests that must wait until the service has seen requests,
        instead of sleeping and hoping. With while_overloaded, a 503 "overloaded" answer
        (every connection slot is taken) means not yet."""
        deadline = time.monotonic() + timeout
        while True:
            status, body, _ = self.call("GET", "/v1/info")
            if status == 200:
                counters = body["counters"]
                if predicate(counters):
                    return counters
            else:
                assert while_overloaded and status == 503, (status, body)
                assert body["error"]["code"] == "overloaded", body
                counters = body
            assert time.monotonic() < deadline, f"counters never matched: {counters}"
            time.sleep(0.005)

    def call(self, method, path, body=None, headers=None, conn=None, token=True, timeout=60):
        """One request; returns (status, parsed JSON body, response headers)."""
        own = conn is None
        conn = conn or self.connect(timeout)
        h = {"Content-Type": "application/json"}
        if token and self.token:
            h["Authorization"] = f"Bearer {self.token}"
        h.update(headers or {})
        data = body if isinstance(body, (bytes, str)) or body is None else json.dumps(body)
        try:
            conn.request(method, path, body=data, headers=h)
            resp = conn.getresponse()
            raw = resp.read()
            return resp.status, json.loads(raw) if raw else None, dict(resp.getheaders())
        finally:
            if own:
                conn.close()

    def stop(self, timeout=STOP_TIMEOUT):
        if self.proc.poll() is None:
            self.signal(signal.SIGTERM)
        return self.wait(timeout)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.kill()
