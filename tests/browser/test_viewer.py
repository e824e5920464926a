"""The viewer page of `vkpick serve --listen`, in a real headless Chromium: a click on the
frame sends a /v1/pick for the pixel under the cursor (the picture plain or scaled) at the
current time, #pick shows the hit `vkpick pick` gives for that pixel and time, the slider
and the arrow keys on the slider change the picture and the pick, hover names the object, the picked
object is highlighted, and the page logs no console error. Screenshots go to the test's
tmp dir (VKPICK_VIEWER_SCREENSHOT=PATH also writes the bunny's there, for the README)."""
import json
import os

import pytest

from serve_support import HttpServer
from suite_support import shared_meshes
from viewer_support import TIMEOUT_MS, Viewer, check_click, cli_pick, clicks_that_hit, serving

# An animated camera over the room, small so that lavapipe renders a frame quickly.
ROOM_CAMERA = {"o0": [-2.5, 1.6, 4.0], "o1": [2.0, 1.2, 3.0], "a0": [0, 0.9, -1], "a1": [0.5, 1.0, -1],
               "duration": 2.0, "up": [0, 1, 0], "width": 160, "height": 120, "fovy_deg": 60,
               "near": 0.1, "far": 50}
# The bunny from the front, a static camera.
BUNNY_CAMERA = {"eye": [-0.02, 0.11, 0.25], "at": [-0.02, 0.1, 0.0], "width": 320, "height": 240,
                "fovy_deg": 40, "near": 0.01, "far": 10}


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("viewer-room")
    camera = d / "cam.json"
    camera.write_text(json.dumps(ROOM_CAMERA))
    s = HttpServer(["--mesh", "builtin:room", "--camera", camera])
    yield s, camera
    assert s.stop() == 0
    assert "validation:" not in s.stderr


def fractions_to_pixels(size, fractions):
    w, h = size
    return [(int(fx * w), int(fy * h)) for fx, fy in fractions]


SPOTS = [(0.5, 0.5), (0.23, 0.71), (0.81, 0.34), (0.6, 0.9), (0.05, 0.08)]


def test_click_picks_the_pixel_under_the_cursor(browser, room, tmp_path):
    server, camera = room
    with Viewer(browser, server, tmp_path, viewport={"width": 1200, "height": 900}) as v:
        assert v.size() == [ROOM_CAMERA["width"], ROOM_CAMERA["height"]]
        assert v.page.is_visible("#time")
        assert v.page.get_attribute("#time", "max") == str(ROOM_CAMERA["duration"]).rstrip("0").rstrip(".")
        pixels = fractions_to_pixels(v.size(), SPOTS)
        for scale in ("1", "2", "1.5", "fit"):
            v.page.select_option("#scale", scale)
            box = v.frame_box()
            if scale != "fit":
                assert box["width"] == pytest.approx(ROOM_CAMERA["width"] * float(scale), abs=0.5)
            for pixel in pixels:
                check_click(v, "builtin:room", camera, pixel)
            v.screenshot(f"room-scale-{scale}.png")
        # The last click hit something: its object is highlighted, and hover names objects.
        hits = [p for p in pixels if cli_pick("builtin:room", camera, p, 0.0)["hit"]]
        assert hits, "no spot hits the room"
        v.click_pixel(*hits[0])
        v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.highlight) > 0")
        box = v.frame_box()
        v.page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        v.page.wait_for_function("() => document.getElementById('hover').textContent.includes('(')")
        hover_picks = [p for p in v.picks if p.get("id") == "hover"]
        assert hover_picks, "hover sent no pick"
        assert not v.errors, v.errors


def test_page_zoom_and_device_scale(browser, room, tmp_path):
    """CSS zoom on the page and a high-density screen change CSS pixels per viewport pixel."""
    server, camera = room
    with Viewer(browser, server, tmp_path, viewport={"width": 900, "height": 700}, device_scale_factor=2) as v:
        v.page.select_option("#scale", "1.5")
        v.page.evaluate("() => { document.body.style.zoom = '1.25' }")
        for pixel in fractions_to_pixels(v.size(), SPOTS[:3]):
            check_click(v, "builtin:room", camera, pixel)
        v.screenshot("room-zoomed.png")
        assert not v.errors, v.errors


def test_time_slider_and_keys_change_picture_and_pick(browser, room, tmp_path):
    server, camera = room
    with Viewer(browser, server, tmp_path, viewport={"width": 1200, "height": 900}) as v:
        v.wait_rendered(0)
        first = v.picture()
        pixel = fractions_to_pixels(v.size(), [(0.5, 0.5)])[0]
        t0, pick0 = check_click(v, "builtin:room", camera, pixel)
        assert t0 == 0
        # The slider to the end of the animation.
        v.page.eval_on_selector("#time", "el => { el.value = el.max; el.dispatchEvent(new Event('input')) }")
        v.wait_rendered(ROOM_CAMERA["duration"])
        assert v.picture() != first, "the picture did not change with the time"
        t1, pick1 = check_click(v, "builtin:room", camera, pixel)
        assert t1 == ROOM_CAMERA["duration"]
        assert pick1["ray"] != pick0["ray"] and pick1["t"] != pick0["t"], (pick0, pick1)
        v.screenshot("room-end.png")
        # One frame back with the left arrow key on the slider (on the picture arrows orbit).
        v.page.focus("#time")
        v.page.keyboard.press("ArrowLeft")
        step_time = ROOM_CAMERA["duration"] - 1 / 30
        v.page.wait_for_function(
            f"() => Math.abs(Number(document.getElementById('frame').dataset.time) - {step_time}) < 1e-9")
        t2, _ = check_click(v, "builtin:room", camera, pixel)
        assert t2 == pytest.approx(step_time, abs=1e-12)
        # Space plays: several frames are shown and the fps is displayed; space pauses.
        shown = int(v.page.get_attribute("#frame", "data-frames"))
        v.page.focus("#frame")
        v.page.keyboard.press(" ")
        v.page.wait_for_function(f"() => Number(document.getElementById('frame').dataset.frames) >= {shown + 3}")
        assert v.page.inner_text("#play") == "Pause"
        v.page.wait_for_function("() => /\\d+ fps/.test(document.getElementById('fps').textContent)")
        v.page.keyboard.press(" ")
        assert v.page.inner_text("#play") == "Play"
        assert not v.errors, v.errors


def test_bunny_static_camera(browser, tmp_path):
    meshes = shared_meshes()
    if meshes is None:
        pytest.skip("../shared/meshes is not there")
    mesh = str(meshes / "stanford-bunny.obj")
    camera = tmp_path / "bunny-cam.json"
    camera.write_text(json.dumps(BUNNY_CAMERA))
    with serving(["--mesh", mesh, "--camera", camera]) as server:
        with Viewer(browser, server, tmp_path, viewport={"width": 1100, "height": 700}) as v:
            assert not v.page.is_visible("#time"), "a static camera shows no slider"
            w, h = v.size()
            pixels = fractions_to_pixels((w, h), [(0.5, 0.5), (0.45, 0.3), (0.62, 0.66)])
            assert clicks_that_hit(v, mesh, camera, pixels) > 0, "no click hit the bunny"
            v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.highlight) > 0")
            v.screenshot("bunny.png")
            if os.environ.get("VKPICK_VIEWER_SCREENSHOT"):
                v.page.screenshot(path=os.environ["VKPICK_VIEWER_SCREENSHOT"])
            assert not v.errors, v.errors


def test_token_is_asked_once_and_camera_panel_applies(browser, tmp_path):
    """A --token service: the page asks for the token, then sends it with every request;
    the camera panel's Apply replaces the camera (PUT /v1/camera), a static one hides the
    slider."""
    token = "a-viewer-token-long-enough"
    camera = tmp_path / "cam.json"
    camera.write_text(json.dumps(ROOM_CAMERA))
    with serving(["--mesh", "builtin:room", "--camera", camera], token=token) as server:
        context = browser.new_context()
        page = context.new_page()
        page.set_default_timeout(TIMEOUT_MS)
        auth = []
        page.on("request", lambda r: "/v1/" in r.url and auth.append(r.headers.get("authorization")))
        errors = []
        page.on("console", lambda m: m.type == "error" and errors.append(m.text))
        page.goto(f"http://127.0.0.1:{server.port}/")
        page.wait_for_selector("#token-form", state="visible")
        page.fill("#token", token)
        page.click("#token-form button")
        page.wait_for_selector("body[data-ready='1']", state="attached")
        assert page.is_visible("#time")
        page.mouse.click(*center(page))
        page.wait_for_function("() => document.getElementById('pick').textContent.trim().startsWith('{')")
        assert auth[0] is None and all(a == f"Bearer {token}" for a in auth[1:]), auth
        # The only console errors: the browser's own line for the first, tokenless 401.
        assert all("401" in e for e in errors) and len(errors) <= 1, errors
        static = {k: ROOM_CAMERA[k] for k in ("width", "height", "fovy_deg", "near", "far")}
        static.update(eye=[0, 1.5, 3], at=[0, 1, 0])
        page.fill("#camera", json.dumps(static))
        page.click("#apply")
        page.wait_for_function("() => document.getElementById('camera-status').textContent === 'applied'")
        assert page.is_hidden("#time-box")
        status, body, _ = server.call("GET", "/v1/info")
        assert body["camera"]["eye"] == [0, 1.5, 3], body["camera"]
        page.fill("#camera", "{\"eye\": [0, 1, 0], \"at\": [0, 1, 0], \"width\": 8, \"height\": 8}")
        page.click("#apply")
        page.wait_for_function("() => document.getElementById('camera-status').textContent.startsWith('bad_request')")
        page.screenshot(path=str(tmp_path / "token-camera.png"), full_page=True)
        context.close()


def center(page):
    box = page.locator("#frame").bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
