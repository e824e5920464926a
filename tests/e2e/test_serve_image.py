"""GET /v1/image and the viewer page of `vkpick serve --listen` over HTTP: the PNG is the
one `vkpick frames --images` writes for the same frame, bad queries are 400 with a clear
error, the token guards the images but not the page, every answer carries the
Content-Security-Policy, and no URL reaches the filesystem."""
import json

import pytest

from conftest import run
from serve_support import HttpServer

# An animated camera over the room, small so lavapipe renders it quickly.
CAMERA = {"o0": [-2.5, 1.6, 4.0], "o1": [2.0, 1.2, 3.0], "a0": [0, 0.9, -1], "a1": [0.5, 1.0, -1],
          "duration": 2.0, "up": [0, 1, 0], "width": 96, "height": 64, "fovy_deg": 60,
          "near": 0.1, "far": 50}
FPS = 4
KINDS = ("shaded", "ids", "objects", "depth")
TOKEN = "an-image-token-of-enough-length"


@pytest.fixture(scope="module")
def camera_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("image-camera") / "cam.json"
    path.write_text(json.dumps(CAMERA))
    return path


@pytest.fixture(scope="module")
def frames_dir(tmp_path_factory, camera_file):
    """`vkpick frames --images all` of the same mesh and camera: the truth."""
    out = tmp_path_factory.mktemp("image-frames") / "out"
    r = run("frames", "--mesh", "builtin:room", "--camera", camera_file, "--fps", FPS, "--out", out,
            "--images", "all", "--quiet")
    assert r.code == 0, r.err
    return out


@pytest.fixture(scope="module")
def server(camera_file):
    s = HttpServer(["--mesh", "builtin:room", "--camera", camera_file])
    yield s
    assert s.stop() == 0
    assert "validation:" not in s.stderr


def get(server, path, headers=None, token=True):
    """(status, raw body, headers) of a GET."""
    conn = server.connect()
    h = dict(headers or {})
    if token and server.token:
        h["Authorization"] = f"Bearer {server.token}"
    try:
        conn.request("GET", path, headers=h)
        resp = conn.getresponse()
        return resp.status, resp.read(), dict(resp.getheaders())
    finally:
        conn.close()


def test_image_bytes_equal_frames_pictures(server, frames_dir):
    for k in (0, 3, 8):  # the first, a middle and the last frame (8 / 4 = 2.0 = duration)
        time = k / FPS
        for kind in KINDS:
            status, body, headers = get(server, f"/v1/image?time={time!r}&kind={kind}")
            assert status == 200, body
            assert headers["Content-Type"] == "image/png"
            want = (frames_dir / f"frame_{k:05d}.{kind}.png").read_bytes()
            assert body == want, f"frame {k} {kind}: {len(body)} bytes, vkpick frames wrote {len(want)}"


def test_image_changes_with_time_and_default_kind_is_shaded(server, frames_dir):
    _, first, _ = get(server, "/v1/image?time=0")
    _, last, _ = get(server, "/v1/image?time=2&kind=shaded")
    assert first == (frames_dir / "frame_00000.shaded.png").read_bytes()
    assert first != last


def test_repeated_image_comes_from_the_cache(server):
    status, body1, h1 = get(server, "/v1/image?time=0.625&kind=depth")
    assert status == 200 and h1["X-Vkpick-Cache"] == "miss"
    frames_before = server.call("GET", "/v1/info")[1]["counters"]["frames"]
    status, body2, h2 = get(server, "/v1/image?time=0.625&kind=ids")
    status, body3, h3 = get(server, "/v1/image?time=0.625&kind=depth")
    assert h2["X-Vkpick-Cache"] == "hit" and h3["X-Vkpick-Cache"] == "hit"
    assert body3 == body1 and body2 != body1
    counters = server.call("GET", "/v1/info")[1]["counters"]
    assert counters["frames"] == frames_before, "a cached image was cast again"
    assert counters["image_cache_hits"] >= 2


@pytest.mark.parametrize("query, code, words", [
    ("time=0&kind=normals", "bad_request", "kind 'normals' is not one of shaded, ids, objects or depth"),
    ("time=abc", "bad_request", "time 'abc' is not a finite number"),
    ("time=nan", "bad_request", "time 'nan' is not a finite number"),
    ("time=", "bad_request", "time '' is not a finite number"),
    ("time=2.5", "bad_request", "outside"),
    ("time=-0.5", "bad_request", "outside"),
    ("time=0&time=1", "bad_request", "parameter 'time' is given more than once"),
    ("time=0&color=red", "bad_request", "unknown parameter 'color'"),
    ("time=0&width=0", "bad_request", "width '0' is not a positive whole number"),
    ("time=0&height=-3", "bad_request", "height '-3' is not a positive whole number"),
    ("time=0&width=5000", "too_large", "past the largest image side, 4096"),
])
def test_bad_image_query_is_a_clear_error(server, query, code, words):
    status, body, headers = get(server, "/v1/image?" + query)
    assert status == (413 if code == "too_large" else 400), body
    assert headers["Content-Type"] == "application/json"
    err = json.loads(body)["error"]
    assert err["code"] == code and words in err["message"], err


def test_image_viewport_can_be_given(server):
    status, body, _ = get(server, "/v1/image?time=1&kind=objects&width=48&height=32")
    assert status == 200
    assert body[:8] == b"\x89PNG\r\n\x1a\n"
    assert body[16:24] == (48).to_bytes(4, "big") + (32).to_bytes(4, "big")


def test_image_is_get_only(server):
    status, body, headers = server.call("POST", "/v1/image", body={})
    assert status == 405 and headers["Allow"] == "GET", body
    assert body["error"]["code"] == "method_not_allowed"


def test_page_is_served_from_the_binary_with_csp(server):
    status, body, headers = get(server, "/")
    assert status == 200 and headers["Content-Type"].startswith("text/html")
    html = body.decode()
    assert 'id="frame"' in html and 'id="time"' in html and 'id="pick"' in html
    assert 'src="/viewer.js"' in html
    csp = headers["Content-Security-Policy"]
    assert "default-src 'none'" in csp and "script-src 'self'" in csp and "connect-src 'self'" in csp
    for path, ctype in (("/viewer.js", "text/javascript"), ("/viewer.css", "text/css"),
                        ("/favicon.svg", "image/svg+xml"), ("/index.html", "text/html")):
        status, body, headers = get(server, path)
        assert status == 200 and headers["Content-Type"].startswith(ctype), path
        assert "Content-Security-Policy" in headers
    # JSON answers carry it too.
    status, _, headers = get(server, "/v1/health")
    assert "Content-Security-Policy" in headers


@pytest.mark.parametrize("path", ["/viewer%2ejs", "/../CMakeLists.txt", "/viewerXjs", "/etc/passwd",
                                  "/viewer/../viewer.js", "/index.html/", "//viewer.js"])
def test_no_url_reaches_the_filesystem(server, path):
    status, body, _ = get(server, path)
    if status == 200:  # a path the server normalised to one of the page's own files
        assert body == get(server, "/viewer.js")[1] or body == get(server, "/")[1], path
    else:
        assert status in (400, 404), (path, status)


def test_foreign_host_is_refused_for_page_and_images(server):
    for path in ("/", "/v1/image?time=0"):
        status, body, _ = get(server, path, headers={"Host": "evil.example:80"})
        assert status == 403, path
        assert json.loads(body)["error"]["code"] == "forbidden"


def test_token_guards_images_not_the_page(camera_file, frames_dir):
    s = HttpServer(["--mesh", "builtin:room", "--camera", camera_file], token=TOKEN)
    try:
        status, body, headers = get(s, "/v1/image?time=0", token=False)
        assert status == 401 and json.loads(body)["error"]["code"] == "unauthorized"
        assert headers["WWW-Authenticate"] == "Bearer"
        status, body, _ = get(s, "/v1/image?time=0", headers={"Authorization": "Bearer wrong-token-wrong-token"},
                              token=False)
        assert status == 401
        status, body, _ = get(s, "/v1/image?time=0&kind=ids")
        assert status == 200 and body == (frames_dir / "frame_00000.ids.png").read_bytes()
        # The page itself holds no data: a browser loads it without the token, then asks.
        status, body, headers = get(s, "/", token=False)
        assert status == 200 and b'id="token-form"' in body
        assert "Content-Security-Policy" in headers
    finally:
        assert s.stop() == 0
