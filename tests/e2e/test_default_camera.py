"""A mesh file without --camera: the default camera (docs/conventions.md, "Default camera").

The expected camera is computed here from the documented rule in float64 numpy and rounded
to float32, independently of vkpick; `vkpick info` must print exactly that, and the
camera-less pick, frames and serve must answer as with that camera given as a file."""
import json
import math

import numpy as np
import pytest

from conftest import shared_meshes
from serve_support import StdioServer

F32 = np.float32


def expected_default_camera(vertices):
    """The documented rule, in float64, rounded to float32 at the end."""
    v = np.asarray(vertices, dtype=np.float32)
    lo, hi = v.min(axis=0).astype(np.float64), v.max(axis=0).astype(np.float64)
    c = (lo + hi) / 2.0
    e = hi - lo
    r = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) / 2.0
    r = max(r, 1e-4 * max(1.0, *np.abs(c)))
    d = 2.0 * r  # r / sin(60 degrees / 2)
    return {"eye": F32([c[0], c[1], c[2] + d]), "at": F32(c), "up": F32([0, 1, 0]),
            "width": 640, "height": 480, "fovy_deg": 60.0,
            "near": F32((d - r) / 2.0), "far": F32(2.0 * (d + r))}


def assert_camera_is(printed, want):
    assert set(printed) == {"eye", "at", "up", "width", "height", "fovy_deg", "near", "far"}, printed
    for key in ("eye", "at", "up"):
        assert np.array_equal(F32(printed[key]), want[key]), (key, printed[key], want[key])
    for key in ("near", "far"):
        assert F32(printed[key]) == want[key], (key, printed[key], want[key])
    assert (printed["width"], printed["height"], printed["fovy_deg"]) == (640, 480, 60)


def obj_text(vertices, faces):
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in np.asarray(vertices, np.float32)]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    return "\n".join(lines) + "\n"


def cube(centre, side):
    h = side / 2.0
    c = np.asarray(centre, np.float64)
    v = np.array([[x, y, z] for z in (-h, h) for y in (-h, h) for x in (-h, h)]) + c
    # Quads of the corners (index bits: x = 1, y = 2, z = 4).
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return v, quads


def soup(seed=11, n=40):
    rng = np.random.default_rng(seed)
    v = (rng.normal(size=(3 * n, 3)) * [3.0, 0.5, 1.5] + [-7.0, 2.0, 40.0]).astype(np.float32)
    return v, [(3 * i, 3 * i + 1, 3 * i + 2) for i in range(n)]


def info_camera(vk, mesh):
    r = vk("info", "--mesh", mesh)
    assert r.code == 0, r.err
    full = json.loads(r.out)["default_camera"]
    r = vk("info", "--mesh", mesh, "--format", "camera")
    assert r.code == 0, r.err
    assert json.loads(r.out) == full  # the camera file is the one in the full output
    assert "\n" not in r.out.strip()
    return full


@pytest.mark.parametrize("name,make", [("cube", lambda: cube((10.0, -5.0, 3.0), 2.0)),
                                       ("soup", soup)])
def test_info_prints_the_documented_default_camera(vk, write, name, make):
    vertices, faces = make()
    mesh = write(f"{name}.obj", obj_text(vertices, faces))
    assert_camera_is(info_camera(vk, mesh), expected_default_camera(vertices))


def test_the_camera_frames_every_vertex(vk, write):
    """Every vertex projects inside the 640x480 viewport, within [near, far]."""
    vertices, faces = soup(seed=3)
    cam = info_camera(vk, write("soup.obj", obj_text(vertices, faces)))
    eye, at = np.array(cam["eye"], np.float64), np.array(cam["at"], np.float64)
    z = (eye - at) / np.linalg.norm(eye - at)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    rel = np.asarray(vertices, np.float64) - eye
    depth = -(rel @ z)
    tan_half = math.tan(math.radians(30.0))
    assert np.all(depth >= cam["near"]) and np.all(depth <= cam["far"])
    assert np.all(np.abs(rel @ y) <= depth * tan_half)
    assert np.all(np.abs(rel @ x) <= depth * tan_half * 640 / 480)


@pytest.mark.parametrize("backend", ["vulkan", "cpu"])
def test_pick_without_camera_hits_the_cube_at_the_centre_pixel(vk, write, backend):
    vertices, faces = cube((10.0, -5.0, 3.0), 2.0)
    mesh = write("cube.obj", obj_text(vertices, faces))
    r = vk("pick", "--mesh", mesh, "--pixel", "320,240", "--pixel", "0,0", "--pixel", "639,479",
           "--backend", backend)
    assert r.code == 0, r.err
    notice = [line for line in r.err.splitlines() if "default camera" in line]
    assert len(notice) == 1 and "no --camera" in notice[0] and "640x480" in notice[0], r.err
    centre, corner, other = r.json_lines()
    assert centre["hit"] is True, centre
    # From +z the front face z = 4 is under the centre; the eye is at z = 3 + 2 sqrt(3).
    assert centre["point"][2] == 4.0
    assert centre["point"][0] == pytest.approx(10.0, abs=0.01)
    assert centre["point"][1] == pytest.approx(-5.0, abs=0.01)
    assert centre["t"] == pytest.approx(2 * math.sqrt(3) - 1, rel=1e-4)
    assert abs(centre["normal"][2]) == 1.0
    # The sphere around the cube fills the view vertically: the corners see past the cube.
    assert corner["hit"] is False and other["hit"] is False


def test_the_printed_camera_gives_the_same_picks_and_frames(vk, write, tmp_path):
    vertices, faces = soup(seed=5, n=200)
    mesh = write("soup.obj", obj_text(vertices, faces))
    cam = tmp_path / "cam.json"
    r = vk("info", "--mesh", mesh, "--format", "camera")
    assert r.code == 0, r.err
    cam.write_text(r.out)
    pixels = [a for p in ("320,240", "0,0", "100,200", "500,300", "639,479", "321,241")
              for a in ("--pixel", p)]
    for backend in ("vulkan", "cpu"):
        plain = vk("pick", "--mesh", mesh, *pixels, "--backend", backend)
        given = vk("pick", "--mesh", mesh, "--camera", cam, *pixels, "--backend", backend)
        assert plain.code == 0 and given.code == 0, (plain.err, given.err)
        assert plain.out == given.out
        assert "default camera" in plain.err and "default camera" not in given.err
        assert any(p["hit"] for p in plain.json_lines())
    # frames: one frame (a static camera), byte-identical.
    outs = []
    for extra in ([], ["--camera", cam]):
        out = tmp_path / f"frames{len(extra)}"
        r = vk("frames", "--mesh", mesh, "--fps", "10", "--out", out, "--quiet", *extra)
        assert r.code == 0, r.err
        outs.append(out)
    names = sorted(p.name for p in outs[0].iterdir())
    assert "frame_00000.npy" in names and "frame_00001.npy" not in names, names
    assert (outs[0] / "frame_00000.npy").read_bytes() == (outs[1] / "frame_00000.npy").read_bytes()
    frame = np.load(outs[0] / "frame_00000.npy")
    assert frame.shape == (480, 640)


def test_serve_without_camera_uses_the_default_camera(vk, write, tmp_path):
    vertices, faces = cube((0.0, 0.0, 0.0), 1.0)
    mesh = write("cube.obj", obj_text(vertices, faces))
    want = json.loads(vk("info", "--mesh", mesh, "--format", "camera").out)
    with StdioServer(["--mesh", mesh, "--backend", "cpu"]) as s:
        info = s.request({"op": "info"})
        pick = s.request({"op": "pick", "pixels": [[320, 240]]})
        assert s.close() == 0
    assert info["camera"] == want
    assert "default camera" in s.stderr
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(want))
    r = vk("pick", "--mesh", mesh, "--camera", cam, "--pixel", "320,240", "--backend", "cpu")
    assert pick["hits"] == r.json_lines(), (pick, r.out)
    assert pick["hits"][0]["hit"] is True


def test_builtin_scenes_keep_their_own_cameras(vk):
    r = vk("pick", "--mesh", "builtin:tri", "--pixel", "80,60")
    assert r.code == 0 and "default camera" not in r.err, r.err
    assert r.json_lines()[0]["ray"]["origin"] == [0.0, 0.0, 3.0]
    cam = json.loads(vk("info", "--mesh", "builtin:tri", "--format", "camera").out)
    assert cam["eye"] == [0.0, 0.0, 3.0] and cam["width"] == 160


def test_a_mesh_of_one_point_gets_a_sane_camera(vk, write):
    mesh = write("point.obj", "v 2 3 4\nv 2 3 4\nv 2 3 4\nf 1 2 3\nf 3 2 1\n")
    cam = info_camera(vk, mesh)
    assert_camera_is(cam, expected_default_camera([[2, 3, 4]]))
    assert cam["near"] > 0 and cam["far"] > cam["near"] and cam["eye"] != cam["at"]
    r = vk("pick", "--mesh", mesh, "--pixel", "320,240")
    assert r.code == 0, r.err
    assert r.json_lines()[0]["hit"] is False  # zero-area triangles never hit


@pytest.mark.parametrize("text,words", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", ["no triangles"]),
    ("", ["no triangles"]),
    ("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ["nan"]),
])
def test_degenerate_meshes_are_refused_clearly(vk, write, text, words):
    mesh = write("bad.obj", text)
    for command in (["pick", "--pixel", "1,1"], ["info", "--format", "camera"]):
        r = vk(*command, "--mesh", mesh)
        assert r.code == 2, (command, r.code, r.err)
        assert r.err.startswith("vkpick: error: ") and len(r.err.strip().splitlines()) == 1, r.err
        for w in words:
            assert w in r.err.lower(), r.err


def test_a_mesh_too_large_for_a_float_camera_asks_for_one(vk, write):
    mesh = write("huge.obj", "v -3e38 -3e38 0\nv 3e38 3e38 0\nv 0 0 3e38\nf 1 2 3\n")
    r = vk("pick", "--mesh", mesh, "--pixel", "1,1")
    assert r.code == 2 and "--camera" in r.err and "huge.obj" in r.err, r.err
    r = vk("info", "--mesh", mesh)
    assert r.code == 0, r.err
    assert json.loads(r.out)["default_camera"] is None
    r = vk("info", "--mesh", mesh, "--format", "camera")
    assert r.code == 2 and "--camera" in r.err, r.err


def test_help_names_the_default_camera(vk):
    for command in ("pick", "frames", "serve"):
        r = vk(command, "--help")
        assert "default camera" in r.out.replace("\n", " "), (command, r.out)
    assert "camera" in vk("info", "--help").out


def test_a_real_mesh_without_camera():
    meshes = shared_meshes()
    if meshes is None or not (meshes / "stanford-bunny.obj").is_file():
        pytest.skip("../shared/meshes/stanford-bunny.obj is not there")
    from conftest import run
    r = run("pick", "--mesh", meshes / "stanford-bunny.obj", "--pixel", "320,240", "--pixel", "0,0")
    assert r.code == 0, r.err
    centre, corner = r.json_lines()
    assert centre["hit"] is True and corner["hit"] is False
