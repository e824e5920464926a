"""The viewer as a tool, in headless Chromium against `vkpick serve --listen`: a drag orbits
(PUT /v1/camera: the camera the service reports moves, the eye keeps its distance from the
pivot, and the canvas is the service's picture of that camera), slow frames come quarter
size first, the hover readout is the service's pick of that pixel, box and lasso
selections are `vkpick select` of the same region, the measurement is the distance and
angle of the picks, the keys orbit, zoom and clear, the scene chooser lists --scene-root
and loads a second scene that then picks as `vkpick pick` does, and the layout fits
1280x720 and 375x667. Screenshots are kept under build/test-artifacts/browser."""
import json
import math
import re

import pytest

from conftest import run_cli
from serve_support import HttpServer
from viewer_support import Viewer, cli_pick, clicks_that_hit, serving

ROOM = {"eye": [0.3, 1.6, 3.5], "at": [0, 0.9, -1], "up": [0, 1, 0], "width": 160, "height": 120,
        "fovy_deg": 60, "near": 0.1, "far": 50}


@pytest.fixture(scope="module")
def room():
    s = HttpServer(["--mesh", "builtin:room"])
    yield s
    assert s.stop() == 0
    assert "validation:" not in s.stderr


def reset(server, tmp_path, camera=ROOM):
    """Gives the service `camera`; returns its file, for the CLI."""
    status, body, _ = server.call("PUT", "/v1/camera", {"camera": camera})
    assert status == 200, body
    path = tmp_path / "cam.json"
    path.write_text(json.dumps(body["camera"]))
    return path


def service_camera(server, tmp_path, name="now.json"):
    status, body, _ = server.call("GET", "/v1/info")
    assert status == 200, body
    path = tmp_path / name
    path.write_text(json.dumps(body["camera"]))
    return body["camera"], path


def open_viewer(browser, server, tmp_path, width=1280, height=720):
    return Viewer(browser, server, tmp_path, viewport={"width": width, "height": height})


def dist(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


def test_drag_orbits_the_camera_the_service_reports(browser, room, tmp_path):
    reset(room, tmp_path)
    _, body, _ = room.call("GET", "/v1/info")
    lo, hi = body["mesh"]["bounds"]["min"], body["mesh"]["bounds"]["max"]
    centre = [(a + b) / 2 for a, b in zip(lo, hi)]
    with open_viewer(browser, room, tmp_path) as v:
        before = v.picture()
        assert v.shows_service_picture()
        frames = v.frames()
        x, y = v.at(80, 60)
        v.drag([(x, y), (x + 120, y + 30)])
        v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.cameras) >= 1")
        v.wait_idle(frames)
        camera, _ = service_camera(room, tmp_path)
        assert camera["eye"] != ROOM["eye"] and "o0" not in camera, camera
        # Orbit turns the eye about the scene's centre (nothing is picked): same distance.
        assert dist(camera["eye"], centre) == pytest.approx(dist(ROOM["eye"], centre), rel=1e-5)
        puts = v.bodies("PUT", "/v1/camera")
        # The service holds the last pose sent, rounded to float.
        assert puts and puts[-1]["camera"]["eye"] == pytest.approx(camera["eye"], rel=1e-7), (puts[-1], camera)
        assert v.picture() != before, "the drag left the picture as it was"
        assert v.shows_service_picture(), "the canvas is not the service's picture of its camera"
        # A right-button drag pans: eye and look-at move by the same vector.
        v.drag([(x, y), (x - 40, y)], button="right")
        v.page.wait_for_function(
            f"() => Number(document.getElementById('frame').dataset.cameras) > {len(puts)}")
        v.wait_idle()
        panned, _ = service_camera(room, tmp_path)
        move = [a - b for a, b in zip(panned["eye"], camera["eye"])]
        move_at = [a - b for a, b in zip(panned["at"], camera["at"])]
        assert dist(move, [0, 0, 0]) > 1e-3 and move == pytest.approx(move_at, abs=1e-5), (move, move_at)
        v.artefact("viewer-orbit-1280x720.png")
        assert not v.errors, v.errors


def test_slow_frames_come_quarter_size_first(browser, tmp_path):
    """With every dispatch 150 ms slow a full frame takes longer than 100 ms: a drag asks for
    a quarter-size picture before the full one."""
    with serving(["--mesh", "builtin:room"], env={"VKPICK_FAULT": "slow@150"}) as s:
        reset(s, tmp_path)
        with open_viewer(browser, s, tmp_path) as v:
            assert int(v.data("#frame", "frame-ms")) > 100
            x, y = v.at(80, 60)
            v.drag([(x, y), (x + 60, y)], steps=3)
            v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.small) >= 1")
            sizes = [u.split("?")[1] for m, u, _ in v.requests if "/v1/image" in u and "width=" in u]
            assert sizes and all("width=40&height=30" in q for q in sizes), sizes
            assert not v.errors, v.errors


def test_hover_reads_out_the_pick_of_that_pixel(browser, room, tmp_path):
    reset(room, tmp_path)
    with open_viewer(browser, room, tmp_path) as v:
        for pixel in [(80, 60), (30, 100), (140, 20)]:
            v.page.mouse.move(*v.at(pixel[0] + 0.5, pixel[1] + 0.5))
            v.page.wait_for_function(
                f"() => document.getElementById('hover').dataset.pixel === '{pixel[0]},{pixel[1]}'")
            text = v.page.inner_text("#hover")
            _, body, _ = room.call("POST", "/v1/pick", {"pixels": [list(pixel)]})
            hit = body["hits"][0]
            assert hit["hit"], hit
            m = re.fullmatch(r"\((\d+), (\d+)\) (.+) \(object (\d+)\), triangle (\d+), t = (\S+), "
                             r"point \[(\S+), (\S+), (\S+)\]", text.strip())
            assert m, text
            assert [int(m[1]), int(m[2])] == list(pixel) and m[3] == hit["object"]["name"]
            assert int(m[4]) == hit["object"]["id"] and int(m[5]) == hit["triangle"]
            assert float(m[6]) == hit["t"] and [float(m[i]) for i in (7, 8, 9)] == hit["point"], (text, hit)
        assert not v.errors, v.errors


def shown_selection(v):
    return v.page.evaluate("""() => [...document.querySelectorAll('#selection li')].map(
        li => [Number(li.dataset.id), Number(li.dataset.pixels)])""")


def cli_select(camera_file, *region):
    return json.loads(run_cli("select", "--mesh", "builtin:room", "--camera", camera_file, *region))


def test_box_and_lasso_select_as_the_cli_does(browser, room, tmp_path):
    camera_file = reset(room, tmp_path)
    with open_viewer(browser, room, tmp_path) as v:
        v.page.select_option("#mode", "select")
        v.drag([v.at(20.5, 30.5), v.at(70.5, 90.5)])
        v.page.wait_for_selector("#selection li")
        rect = v.bodies("POST", "/v1/select")[-1]["rect"]
        assert rect == [20, 30, 70, 90]
        truth = cli_select(camera_file, "--rect", ",".join(map(str, rect)))
        assert shown_selection(v) == [[o["id"], o["pixels"]] for o in truth["objects"]], truth
        assert f"{truth['pixels']} pixels, {truth['background']} background" in v.page.inner_text("#selection")
        v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.highlight) > 0")
        v.artefact("viewer-box-select-1280x720.png")
        # Select-through counts every depth, as `vkpick select --through`.
        v.page.check("#through")
        v.drag([v.at(100.5, 10.5), v.at(150.5, 100.5)])
        v.page.wait_for_function("() => document.getElementById('selection').textContent.includes('select-through')")
        body = v.bodies("POST", "/v1/select")[-1]
        assert body["through"] is True and body["rect"] == [100, 10, 150, 100]
        truth = cli_select(camera_file, "--rect", "100,10,150,100", "--through")
        assert shown_selection(v) == [[o["id"], o["pixels"]] for o in truth["objects"]], truth
        # A lasso: the polygon the page sent, as the CLI selects it.
        v.page.uncheck("#through")
        v.page.select_option("#mode", "lasso")
        before = len(v.bodies("POST", "/v1/select"))
        v.drag([v.at(30, 20), v.at(130, 25), v.at(120, 100), v.at(40, 110)], steps=6)
        v.page.wait_for_function(f"() => document.querySelectorAll('#selection li').length > 0")
        bodies = v.bodies("POST", "/v1/select")
        assert len(bodies) == before + 1 and "polygon" in bodies[-1], bodies[-1]
        polygon = bodies[-1]["polygon"]
        # The path of the drag, in viewport pixel coordinates, from its start to its end.
        assert polygon[0] == pytest.approx([30, 20], abs=0.05) and polygon[-1] == pytest.approx([40, 110], abs=0.05)
        for corner in [(130, 25), (120, 100)]:
            assert min(dist(p, corner) for p in polygon) < 0.05, (corner, polygon)
        v.page.wait_for_function("() => !document.getElementById('selection').textContent.includes('select-through')")
        truth = cli_select(camera_file, "--polygon", " ".join(f"{x!r},{y!r}" for x, y in polygon))
        assert truth["pixels"] > 1000, truth
        assert shown_selection(v) == [[o["id"], o["pixels"]] for o in truth["objects"]], truth
        # Escape clears the selection.
        v.page.focus("#frame")
        v.page.keyboard.press("Escape")
        assert shown_selection(v) == []
        assert not v.errors, v.errors


def test_measure_is_the_distance_and_angle_of_the_picks(browser, room, tmp_path):
    camera_file = reset(room, tmp_path)
    with open_viewer(browser, room, tmp_path) as v:
        v.page.select_option("#mode", "measure")
        pixels = [(20, 100), (80, 60), (140, 95)]
        points = []
        for i, pixel in enumerate(pixels):
            v.click_pixel(*pixel)
            v.page.wait_for_function(f"() => document.getElementById('measure').dataset.points === '{i + 1}'")
            points.append(cli_pick("builtin:room", camera_file, pixel, 0.0)["point"])
        a, b, c = points
        assert float(v.data("#measure", "distance")) == pytest.approx(dist(a, b), rel=1e-12)
        u, w = [x - y for x, y in zip(a, b)], [x - y for x, y in zip(c, b)]
        cos = sum(x * y for x, y in zip(u, w)) / (dist(a, b) * dist(c, b))
        assert float(v.data("#measure", "angle")) == pytest.approx(math.degrees(math.acos(cos)), rel=1e-9)
        text = v.page.inner_text("#measure")
        assert f"|AB| = " in text and "angle ABC = " in text, text
        v.artefact("viewer-measure-1280x720.png")
        assert not v.errors, v.errors


def test_keys_orbit_zoom_and_focus(browser, room, tmp_path):
    reset(room, tmp_path)
    _, info, _ = room.call("GET", "/v1/info")
    b = info["mesh"]["bounds"]
    centre = [(x + y) / 2 for x, y in zip(b["min"], b["max"])]
    with open_viewer(browser, room, tmp_path) as v:
        # Tab reaches the picture through the controls.
        for _ in range(30):
            v.page.keyboard.press("Tab")
            if v.page.evaluate("() => document.activeElement.id") == "frame":
                break
        assert v.page.evaluate("() => document.activeElement.id") == "frame"
        v.page.keyboard.press("ArrowLeft")
        v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.cameras) >= 1")
        turned, _ = service_camera(room, tmp_path)
        assert turned["eye"] != ROOM["eye"]
        assert dist(turned["eye"], centre) == pytest.approx(dist(ROOM["eye"], centre), rel=1e-5)
        v.page.keyboard.press("+")
        v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.cameras) >= 2")
        zoomed, _ = service_camera(room, tmp_path)
        assert dist(zoomed["eye"], centre) == pytest.approx(0.8 * dist(turned["eye"], centre), rel=1e-5)
        assert not v.errors, v.errors


def test_layout_fits_desktop_and_phone(browser, room, tmp_path):
    reset(room, tmp_path)
    for w, h in [(1280, 720), (375, 667)]:
        with open_viewer(browser, room, tmp_path, w, h) as v:
            overflow = v.page.evaluate("() => document.documentElement.scrollWidth - window.innerWidth")
            assert overflow <= 0, f"{w}x{h}: the page is {overflow} px wider than the window"
            box = v.frame_box()
            assert box["x"] >= 0 and box["x"] + box["width"] <= w and box["width"] > 0.5 * min(w, 640)
            if w == 1280:
                assert box["y"] + box["height"] <= h, "the picture is not whole in the first screen"
                aside = v.page.locator("aside").bounding_box()
                assert aside["x"] >= box["x"] + box["width"], "the panels are not beside the picture"
            # Every control is reachable and no wider than the window.
            for sel in ["#mode", "#through", "#kind", "#scale", "#home", "#clear", "#scene"]:
                c = v.page.locator(sel).bounding_box()
                assert c and c["x"] >= 0 and c["x"] + c["width"] <= w, (sel, c)
            v.page.mouse.move(*v.at(80.5, 60.5))
            v.page.wait_for_function("() => document.getElementById('hover').dataset.pixel === '80,60'")
            v.artefact(f"viewer-{w}x{h}.png")
            assert not v.errors, v.errors


OBJ_QUAD = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n"
OBJ_TETRA = ("o tetra\nv 0 0 0\nv 2 0 0\nv 0 2 0\nv 0 0 2\n"
             "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")


def test_scene_chooser_lists_the_root_and_loads_a_second_scene(browser, tmp_path):
    root = tmp_path / "scenes"
    (root / "sub").mkdir(parents=True)
    (root / "quad.obj").write_text(OBJ_QUAD)
    (root / "sub" / "tetra.obj").write_text(OBJ_TETRA)
    (root / "notes.txt").write_text("not a mesh")
    (tmp_path / "outside.obj").write_text(OBJ_QUAD)
    (root / "out-link.obj").symlink_to(tmp_path / "outside.obj")
    token = "a-viewer-token-long-enough"
    with serving(["--mesh", root / "quad.obj", "--scene-root", root], token=token) as s:
        status, listing, _ = s.call("GET", "/v1/scenes")
        assert status == 200 and listing["scenes"] == ["quad.obj", "sub/tetra.obj"], listing
        with Viewer(browser, s, tmp_path, token=token, viewport={"width": 1280, "height": 720}) as v:
            page = v.page
            options = page.eval_on_selector_all("#scene option", "os => os.map(o => o.value)")
            assert options == ["quad.obj", "sub/tetra.obj"], options
            assert page.input_value("#scene") == "quad.obj"
            old_hash = v.data("#frame", "mesh-hash")
            page.select_option("#scene", "sub/tetra.obj")
            page.wait_for_function(f"() => document.getElementById('frame').dataset.meshHash !== '{old_hash}'")
            page.wait_for_function("() => Number(document.getElementById('frame').dataset.cameras) >= 1")
            _, info, _ = s.call("GET", "/v1/info")
            assert info["mesh"]["source"].endswith("sub/tetra.obj") and info["mesh"]["triangles"] == 4
            camera, camera_file = service_camera(s, tmp_path)
            assert camera["at"] == pytest.approx([1, 1, 1]), camera  # the tetrahedron's box centre
            v.wait_idle()
            v.artefact("viewer-scene-chooser-1280x720.png")
            # Around the tetrahedron's centroid (0.5, 0.5, 0.5), and a corner that misses.
            pixels = [(268, 292), (250, 300), (290, 280), (10, 10)]
            assert clicks_that_hit(v, str(root / "sub" / "tetra.obj"), camera_file, pixels) == 3
            assert not v.errors, v.errors


def test_animation_panel_and_time_of_a_moving_scene(browser, tmp_path):
    """builtin:orbit moves: #animation shows the animation info says it plays (a list to read,
    the service cannot switch), and once a drag makes the camera static the slider still
    covers the scene's animation."""
    with serving(["--mesh", "builtin:orbit"]) as s:
        _, info, _ = s.call("GET", "/v1/info")
        mesh = info["mesh"]
        assert mesh["moves"] and mesh["animations"] and mesh["animation"] == 0, mesh
        with open_viewer(browser, s, tmp_path) as v:
            chosen = mesh["animations"][0]
            assert v.page.is_disabled("#animation")
            assert v.page.input_value("#animation") == "0"
            label = v.page.eval_on_selector("#animation", "s => s.selectedOptions[0].textContent")
            assert label.startswith(chosen["name"] or "#0") and f"{chosen['duration']:g} s" in label, label
            x, y = v.at(v.size()[0] / 2, v.size()[1] / 2)
            v.drag([(x, y), (x + 50, y + 10)])
            v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.cameras) >= 1")
            camera, _ = service_camera(s, tmp_path)
            assert "eye" in camera, camera
            assert v.page.is_visible("#time")
            assert float(v.page.get_attribute("#time", "max")) == mesh["duration"]
            assert not v.errors, v.errors


def test_animation_panel_of_every_animation_together(browser, tmp_path):
    """A file whose two animations target no node property twice plays both: #animation
    lists them and shows "all" (info's mesh.animation)."""
    from test_animation_all import two_animations_doc
    path = tmp_path / "two.gltf"
    path.write_text(json.dumps(two_animations_doc().json()))
    with serving(["--mesh", path]) as s:
        _, info, _ = s.call("GET", "/v1/info")
        assert info["mesh"]["animation"] == "all", info["mesh"]
        with open_viewer(browser, s, tmp_path) as v:
            assert v.page.input_value("#animation") == "all"
            labels = v.page.eval_on_selector("#animation", "s => [...s.options].map(o => o.textContent)")
            assert labels == ["slide (2 s)", "spin (1 s)", "all 2 together"], labels
            assert not v.errors, v.errors


def touch(cdp, kind, points):
    cdp.send("Input.dispatchTouchEvent",
             {"type": kind, "touchPoints": [{"x": x, "y": y, "id": i} for i, (x, y) in enumerate(points)]})


def test_touch_orbits_and_pinch_zooms(browser, room, tmp_path):
    """On a touch screen one finger orbits and two pinch: spreading them brings the eye
    nearer the pivot (the scene's centre) along the same line of sight."""
    reset(room, tmp_path)
    _, info, _ = room.call("GET", "/v1/info")
    b = info["mesh"]["bounds"]
    centre = [(x + y) / 2 for x, y in zip(b["min"], b["max"])]
    with Viewer(browser, room, tmp_path, viewport={"width": 375, "height": 667}, has_touch=True, is_mobile=True) as v:
        cdp = v.context.new_cdp_session(v.page)
        x, y = v.at(80, 60)
        touch(cdp, "touchStart", [(x, y)])
        for k in range(1, 6):
            touch(cdp, "touchMove", [(x + 12 * k, y)])
        touch(cdp, "touchEnd", [])
        v.page.wait_for_function("() => Number(document.getElementById('frame').dataset.cameras) >= 1")
        v.wait_idle()
        turned, _ = service_camera(room, tmp_path)
        assert turned["eye"] != ROOM["eye"]
        assert dist(turned["eye"], centre) == pytest.approx(dist(ROOM["eye"], centre), rel=1e-5)
        cameras = int(v.data("#frame", "cameras"))
        touch(cdp, "touchStart", [(x - 20, y), (x + 20, y)])
        for k in range(1, 6):
            touch(cdp, "touchMove", [(x - 20 - 8 * k, y), (x + 20 + 8 * k, y)])
        touch(cdp, "touchEnd", [])
        v.page.wait_for_function(f"() => Number(document.getElementById('frame').dataset.cameras) > {cameras}")
        v.wait_idle()
        pinched, _ = service_camera(room, tmp_path)
        # Zoomed by the fingers' spread, 40 to 120 CSS pixels: a third of the distance.
        assert dist(pinched["eye"], centre) == pytest.approx(dist(turned["eye"], centre) / 3, rel=1e-4)
        v.artefact("viewer-touch-375x667.png")
        assert not v.errors, v.errors
