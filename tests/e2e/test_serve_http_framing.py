"""HTTP framing against `vkpick serve --listen` over raw sockets (docs/service.md, "HTTP
framing"): chunked bodies, duplicate, conflicting, negative and overflowing Content-Length,
Content-Length with Transfer-Encoding, unknown codings, bodies on GET, over-long request
lines and header fields. Each refused request gets its status and a JSON error, and its
connection is closed: the request smuggled behind it is never answered."""
import json
import socket

import pytest

from conftest import SQUARE_OBJ, STATIC_CAMERA
from serve_support import HttpServer

PICK = json.dumps({"id": 1, "pixels": [[50, 50]]}).encode()
# What a proxy that framed the bytes otherwise would see as a second request.
SMUGGLED = b"GET /v1/info HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"


def exchange(port, data, timeout=20):
    """Sends data on one connection and reads until the service closes it (or timeout);
    returns (the responses [(status, headers, body)], whether the service closed it)."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        s.sendall(data)
        raw, closed = b"", False
        try:
            while chunk := s.recv(65536):
                raw += chunk
            closed = True
        except socket.timeout:
            pass
    return parse_responses(raw), closed


def parse_responses(raw):
    out = []
    while raw:
        head, sep, rest = raw.partition(b"\r\n\r\n")
        assert sep, raw[:300]
        lines = head.decode("latin-1").split("\r\n")
        status = int(lines[0].split()[1])
        headers = {k.strip().lower(): v.strip() for k, v in (l.split(":", 1) for l in lines[1:])}
        n = int(headers.get("content-length", 0))
        out.append((status, headers, rest[:n]))
        raw = rest[n:]
    return out


def request(method, path, headers, body=b"", version="HTTP/1.1"):
    lines = [f"{method} {path} {version}", "Host: 127.0.0.1", *headers]
    return ("\r\n".join(lines) + "\r\n\r\n").encode() + body


def chunked(body, size=None):
    """body as one chunk and the last chunk; size: the chunk-size text to send."""
    return (f"{len(body):x}" if size is None else size).encode() + b"\r\n" + body + b"\r\n0\r\n\r\n"


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    d = tmp_path_factory.mktemp("framing")
    (d / "square.obj").write_text(SQUARE_OBJ)
    (d / "cam.json").write_text(json.dumps(STATIC_CAMERA))
    with HttpServer(["--mesh", d / "square.obj", "--camera", d / "cam.json",
                     "--max-request-bytes", "65536", "--read-deadline-ms", "5000"]) as s:
        yield s
        assert s.stop() == 0


def expect_refused(server, data, status, phrase):
    """One answer, `status` with a JSON error naming the problem, then the connection
    closed: the smuggled request behind it is never answered."""
    responses, closed = exchange(server.port, data + SMUGGLED)
    assert len(responses) == 1, [(s, b[:200]) for s, _, b in responses]
    got, headers, body = responses[0]
    assert got == status, (got, body)
    assert headers.get("connection") == "close", headers
    assert closed, "the connection stayed open after a refused framing"
    if phrase is not None:
        error = json.loads(body)["error"]
        assert phrase in error["message"], error


BAD_LENGTHS = [
    (["Content-Length: 5", "Content-Length: 5"], 400, "more than one Content-Length"),
    ([f"Content-Length: {len(PICK)}", "Content-Length: 3"], 400, "more than one Content-Length"),
    ([f"Content-Length: {len(PICK)}, {len(PICK)}"], 400, "is not a decimal number"),
    (["Content-Length: -1"], 400, "'-1' is not a decimal number"),
    (["Content-Length: +5"], 400, "is not a decimal number"),
    (["Content-Length: 0x10"], 400, "is not a decimal number"),
    (["Content-Length: 18446744073709551616"], 400, "overflows"),
    (["Content-Length: 340282366920938463463374607431768211456"], 400, "overflows"),
    (["Content-Length: 18446744073709551615"], 413, "--max-request-bytes"),
    (["Content-Length: 65537"], 413, "past 65536 bytes"),
]


@pytest.mark.parametrize("headers,status,phrase", BAD_LENGTHS)
def test_bad_content_length_is_refused_and_closed(server, headers, status, phrase):
    expect_refused(server, request("POST", "/v1/pick", headers, PICK), status, phrase)


BAD_CODINGS = [
    # RFC 9112 section 6.3: Transfer-Encoding with Content-Length is a smuggling attempt.
    (["Transfer-Encoding: chunked", f"Content-Length: {len(PICK)}"], "HTTP/1.1", 400,
     "both Transfer-Encoding and Content-Length"),
    ([f"Content-Length: {len(PICK)}", "Transfer-Encoding: chunked"], "HTTP/1.1", 400,
     "both Transfer-Encoding and Content-Length"),
    (["Transfer-Encoding: gzip"], "HTTP/1.1", 400, "final coding is not chunked"),
    (["Transfer-Encoding: chunked, identity"], "HTTP/1.1", 400, "final coding is not chunked"),
    (["Transfer-Encoding: chunked", "Transfer-Encoding: chunked"], "HTTP/1.1", 400, "more than once"),
    (["Transfer-Encoding: gzip, chunked"], "HTTP/1.1", 501, "'gzip' is not supported"),
    (["Transfer-Encoding: chunked"], "HTTP/1.0", 400, "HTTP/1.0"),
]


@pytest.mark.parametrize("headers,version,status,phrase", BAD_CODINGS)
def test_bad_transfer_encoding_is_refused_and_closed(server, headers, version, status, phrase):
    expect_refused(server, request("POST", "/v1/pick", headers, chunked(PICK), version), status, phrase)


def test_a_body_on_get_is_refused_and_closed(server):
    # httplib reads no body for a GET: the body's bytes would be the next request.
    expect_refused(server, request("GET", "/v1/health", [f"Content-Length: {len(SMUGGLED)}"]), 400,
                   "on a request that takes none")
    expect_refused(server, request("GET", "/v1/health", ["Transfer-Encoding: chunked"], chunked(b"x")),
                   400, "takes no body")


def test_over_long_request_line_and_headers_are_refused_and_closed(server):
    expect_refused(server, request("GET", "/v1/health?" + "x" * 9000, []), 414, None)
    expect_refused(server, request("GET", "/v1/health", ["X-Long: " + "y" * 9000]), 400, None)
    expect_refused(server, request("GET", "/v1/health", [f"X-{i}: 1" for i in range(101)]), 431,
                   "more than 100 header fields")
    expect_refused(server, request("GET", "/v1/health", [f"X-{i}: " + "z" * 8000 for i in range(5)]),
                   431, "past 32768 bytes")


@pytest.mark.parametrize("size", ["zz", "-1", "0x5", "ffffffffffffffffff", ""])
def test_malformed_chunk_size_is_refused_and_closed(server, size):
    expect_refused(server, request("POST", "/v1/pick", ["Transfer-Encoding: chunked"], chunked(PICK, size)),
                   400, None)


def test_chunked_body_is_read_then_the_connection_closed(server):
    # Chunked bodies are HTTP/1.1 (RFC 9112 section 7.1): decoded and answered. httplib's
    # chunk parser is laxer than the RFC's grammar, so the connection carries no request
    # after a chunked one: the one behind it is never read.
    body = chunked(PICK[:10])[:-5] + chunked(PICK[10:])  # two chunks, then the last
    pick = request("POST", "/v1/pick", ["Transfer-Encoding: chunked", "Content-Type: application/json"], body)
    responses, closed = exchange(server.port, pick + SMUGGLED)
    assert [st for st, _, _ in responses] == [200] and closed, [(st, b[:200]) for st, _, b in responses]
    status, headers, answer = responses[0]
    assert headers.get("connection") == "close", headers
    r = json.loads(answer)
    assert r["id"] == 1 and r["hits"][0]["hit"], r


def parse_responses_partial(raw):
    """The whole responses at the start of raw."""
    out = []
    while True:
        head, sep, rest = raw.partition(b"\r\n\r\n")
        if not sep:
            return out
        n = 0
        for line in head.split(b"\r\n")[1:]:
            k, _, v = line.partition(b":")
            if k.strip().lower() == b"content-length":
                n = int(v)
        if len(rest) < n:
            return out
        out.append(head)
        raw = rest[n:]


def test_content_length_body_keeps_the_connection(server):
    # The well-framed request on the same connection: answered, and the next one too.
    data = request("POST", "/v1/pick", [f"Content-Length: {len(PICK)}"], PICK) + request("GET", "/v1/health", [])
    with socket.create_connection(("127.0.0.1", server.port), timeout=20) as s:
        s.sendall(data)
        raw = b""
        while len(parse_responses_partial(raw)) < 2:
            chunk = s.recv(65536)
            assert chunk, f"closed after {raw[:400]}"
            raw += chunk
    statuses = [st for st, _, _ in parse_responses(raw)]
    assert statuses == [200, 200], statuses
