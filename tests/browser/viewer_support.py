"""The viewer page in a Chromium page, for the browser tests: pointer gestures at viewport
pixels, what the page shows, the service a test owns (serving), and the screenshots kept as test artefacts (in
build/test-artifacts/browser, or VKPICK_TEST_ARTIFACTS)."""
import contextlib
import json
import os
import pathlib

from conftest import VKPICK, run_cli
from serve_support import HttpServer

TIMEOUT_MS = 120_000  # a frame under validation layers on lavapipe
ARTIFACTS = pathlib.Path(os.environ.get("VKPICK_TEST_ARTIFACTS",
                                        pathlib.Path(VKPICK).resolve().parents[1] / "test-artifacts" / "browser"))


class Viewer:
    """A page on the viewer, recording its API requests and console errors."""

    def __init__(self, browser, server, tmp_path, token=None, **context):
        self.context = browser.new_context(**context)
        self.page = self.context.new_page()
        if token:  # as if the page had asked for it already
            self.page.add_init_script(f"sessionStorage.setItem('vkpick-token', {json.dumps(token)})")
        self.page.set_default_timeout(TIMEOUT_MS)
        self.errors = []
        self.picks = []     # the JSON bodies of the page's /v1/pick requests, in order
        self.requests = []  # (method, url, JSON body or None) of every /v1/ request
        self.tmp_path = tmp_path
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", self._request)
        self.page.goto(f"http://127.0.0.1:{server.port}/")
        self.page.wait_for_selector("body[data-ready='1']", state="attached")

    def _request(self, request):
        if "/v1/" not in request.url:
            return
        body = json.loads(request.post_data) if request.post_data else None
        self.requests.append((request.method, request.url, body))
        if request.url.endswith("/v1/pick") and request.method == "POST":
            self.picks.append(body)

    def bodies(self, method, path):
        return [b for m, u, b in self.requests if m == method and u.split("?")[0].endswith(path)]

    def frame_box(self):
        return self.page.locator("#frame").bounding_box()

    def size(self):
        return self.page.evaluate("() => [document.getElementById('frame').width, "
                                  "document.getElementById('frame').height]")

    def at(self, px, py):
        """The page position of viewport point (px, py) (pixel (x, y)'s centre is x + 0.5)."""
        box = self.frame_box()
        w, h = self.size()
        return box["x"] + px * box["width"] / w, box["y"] + py * box["height"] / h

    def data(self, selector, name):
        return self.page.get_attribute(selector, f"data-{name}")

    def frames(self):
        return int(self.data("#frame", "frames") or 0)

    def wait_idle(self, frames=None):
        """Waits until nothing is being rendered (and a frame later than `frames` is on show)."""
        if frames is not None:
            self.page.wait_for_function(
                f"() => Number(document.getElementById('frame').dataset.frames) > {frames}")
        self.page.wait_for_function("() => document.getElementById('frame').dataset.busy === '0'")

    def drag(self, points, button="left", steps=8):
        """Presses at the first page position, moves through the others, releases at the last."""
        self.page.mouse.move(*points[0])
        self.page.mouse.down(button=button)
        for p in points[1:]:
            self.page.mouse.move(*p, steps=steps)
        self.page.mouse.up(button=button)

    def picture(self):
        """The canvas's pixels, as a data URL."""
        return self.page.evaluate("() => document.getElementById('frame').toDataURL()")

    def shows_service_picture(self, time=0.0, kind="shaded"):
        """Whether the canvas holds exactly GET /v1/image's picture of the service's camera."""
        return self.page.evaluate("""async ([time, kind]) => {
            const f = document.getElementById('frame');
            const res = await fetch('/v1/image?time=' + time + '&kind=' + kind);
            const bmp = await createImageBitmap(await res.blob());
            if (bmp.width !== f.width || bmp.height !== f.height) return false;
            const c = new OffscreenCanvas(f.width, f.height).getContext('2d');
            c.drawImage(bmp, 0, 0);
            const a = c.getImageData(0, 0, f.width, f.height).data;
            const b = f.getContext('2d').getImageData(0, 0, f.width, f.height).data;
            return a.every((v, i) => v === b[i]);
        }""", [time, kind])

    def click_pixel(self, px, py):
        """Clicks the middle of viewport pixel (px, py) as the page shows it; returns the
        click's /v1/pick request body and the hit #pick shows."""
        before = len(self.clicks())
        self.page.evaluate("() => { document.getElementById('pick').textContent = '' }")
        self.page.mouse.click(*self.at(px + 0.5, py + 0.5))
        self.page.wait_for_function(
            "() => document.getElementById('pick').textContent.trim().startsWith('{')")
        clicks = self.clicks()
        assert len(clicks) == before + 1, clicks
        return clicks[-1], json.loads(self.page.inner_text("#pick"))

    def clicks(self):
        return [p for p in self.picks if p.get("id") == "click"]

    def wait_rendered(self, time):
        self.page.wait_for_function(f"() => Number(document.getElementById('frame').dataset.time) === {time!r}")

    def screenshot(self, name):
        self.page.screenshot(path=str(self.tmp_path / name), full_page=True)

    def artefact(self, name):
        """A full-page screenshot kept under ARTIFACTS; returns its path."""
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        path = ARTIFACTS / name
        self.page.screenshot(path=str(path), full_page=True)
        return path

    def close(self):
        self.context.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def cli_pick(mesh, camera_file, pixel, time):
    out = run_cli("pick", "--mesh", mesh, "--camera", camera_file, "--pixel", f"{pixel[0]},{pixel[1]}",
                  "--time", repr(time))
    return json.loads(out.splitlines()[0])


def check_click(viewer, mesh, camera_file, pixel):
    """Clicks pixel; the request carries it and the current time, and #pick is what
    `vkpick pick` answers for them."""
    request, shown = viewer.click_pixel(*pixel)
    assert request["pixels"] == [list(pixel)], request
    time = request["time"]
    truth = cli_pick(mesh, camera_file, pixel, time)
    assert shown["pixel"] == list(pixel)
    assert shown["hit"] == truth["hit"] and shown["triangle"] == truth["triangle"], (shown, truth)
    assert shown["object"] == truth["object"]
    return time, shown


def clicks_that_hit(viewer, mesh, camera_file, pixels):
    """check_click on each pixel in turn; how many of them hit something."""
    return sum(check_click(viewer, mesh, camera_file, pixel)[1]["hit"] for pixel in pixels)


@contextlib.contextmanager
def serving(args, **kwargs):
    """An HttpServer for the block; at its end the service must stop cleanly (exit 0)."""
    server = HttpServer(args, **kwargs)
    try:
        yield server
    finally:
        assert server.stop() == 0
