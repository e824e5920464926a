"""`vkpick pick` end to end: hand-computed picks, the JSON schema, the CPU backend."""
import math

import pytest

from conftest import SQUARE_OBJ, STATIC_CAMERA

FIELDS = {"pixel", "time", "hit", "triangle", "object", "t", "point", "barycentric", "normal", "ray"}


def test_help_and_version(vk):
    r = vk("--help")
    assert r.code == 0 and "pick" in r.out and "devices" in r.out
    r = vk("pick", "--help")
    assert r.code == 0 and "--pixel" in r.out and "--time" in r.out
    r = vk("--version")
    assert r.code == 0 and r.out.startswith("vkpick ")


def test_no_command_is_an_error(vk):
    r = vk()
    assert r.code == 2


def test_centre_of_square_hand_computed(vk, write):
    mesh = write("square.obj", SQUARE_OBJ)
    cam = write("cam.json", STATIC_CAMERA)
    # Pixel (50, 50) of 100x100: xn = -1 + 2 * 50.5/100 = 0.01, yn = 1 - 2 * 50.5/100 = -0.01.
    r = vk("pick", "--mesh", mesh, "--camera", cam, "--pixel", "50,50")
    assert r.code == 0, r.err
    [p] = r.json_lines()
    assert set(p) == FIELDS
    assert p["hit"] is True and p["pixel"] == [50, 50] and p["time"] == 0
    assert p["object"] == {"id": 0, "name": "square"}
    d = [0.01, -0.01, -1.0]
    norm = math.sqrt(sum(c * c for c in d))
    assert p["ray"]["origin"] == [0, 0, 0]
    # xn = -1 + 2 * 0.505 cancels, so float32 rounding shows at ~1e-8 absolute.
    assert p["ray"]["direction"] == pytest.approx([c / norm for c in d], abs=3e-8)
    assert p["t"] == pytest.approx(5 * norm, rel=1e-6)
    assert p["point"] == pytest.approx([0.05, -0.05, -5], abs=1e-6)
    assert p["normal"] == pytest.approx([0, 0, 1], abs=1e-7)
    # Fan (v0, v1, v2), (v0, v2, v3): the point (0.05, -0.05) is below the diagonal y = x,
    # so triangle 0, with p - v0 = a (v1 - v0) + b (v2 - v0): a = 0.05, b = 0.475.
    assert p["triangle"] == 0
    a, b, c = p["barycentric"]
    assert a == pytest.approx(0.05, abs=1e-6) and b == pytest.approx(0.475, abs=1e-6)
    assert c == pytest.approx(0.475, abs=1e-6)


def test_top_left_pixel_and_miss(vk, write):
    mesh = write("square.obj", SQUARE_OBJ)
    cam = dict(STATIC_CAMERA, frustum={"l": -2, "r": 2, "b": -2, "t": 2, "n": 1, "f": 100})
    cam = write("cam.json", cam)
    # Pixel (0, 0) is the top-left: xn = -2 + 4 * 0.5/100 = -1.98, yn = 1.98, so the ray
    # reaches z = -5 at (-9.9, 9.9): a miss. Pixel (40, 10): xn = -0.38, yn = 1.58 ->
    # (-1.9, 7.9): a miss too.
    r = vk("pick", "--mesh", mesh, "--camera", cam, "--pixel", "0,0", "--pixel", "40,10")
    assert r.code == 0, r.err
    miss, miss2 = r.json_lines()
    assert miss["hit"] is False and miss["pixel"] == [0, 0]
    for key in ("triangle", "object", "t", "point", "barycentric", "normal"):
        assert miss[key] is None
    assert miss2["hit"] is False
    # Pixel (45, 45): xn = -0.18, yn = 0.18 -> (-0.9, 0.9), above the diagonal y = x.
    r = vk("pick", "--mesh", mesh, "--camera", cam, "--pixel", "45,45")
    [p] = r.json_lines()
    assert p["hit"] is True and p["triangle"] == 1  # above the diagonal: (v0, v2, v3)
    assert p["point"] == pytest.approx([-0.9, 0.9, -5], abs=1e-5)


def test_near_far_clipping(vk, write):
    mesh = write("square.obj", SQUARE_OBJ)
    for n, f, expect in ((1, 4.9, False), (5.1, 10, False), (4.9, 5.1, True)):
        cam = write("cam.json", dict(STATIC_CAMERA, frustum={"l": -n, "r": n, "b": -n, "t": n, "n": n, "f": f}))
        [p] = vk("pick", "--mesh", mesh, "--camera", cam, "--pixel", "50,50").json_lines()
        assert p["hit"] is expect, (n, f)


def test_animated_camera(vk, write):
    mesh = write("square.obj", SQUARE_OBJ)
    cam = {"o0": [0, 0, 0], "o1": [0, 0, 4], "a0": [0, 0, -1], "a1": [0, 0, 3], "duration": 2,
           "up": [0, 1, 0], "width": 101, "height": 101, "fovy_deg": 90, "near": 0.5, "far": 50}
    cam = write("cam.json", cam)
    # Pixel (50, 50) of 101x101 is the exact centre: the ray runs along -z.
    for tau, eye_z in ((0, 0), (1, 2), (2, 4)):
        [p] = vk("pick", "--mesh", mesh, "--camera", cam, "--time", tau, "--pixel", "50,50").json_lines()
        assert p["time"] == tau
        assert p["ray"]["origin"] == pytest.approx([0, 0, eye_z])
        assert p["t"] == pytest.approx(5 + eye_z, rel=1e-6)


def test_text_format(vk, write):
    mesh = write("square.obj", SQUARE_OBJ)
    cam = write("cam.json", STATIC_CAMERA)
    r = vk("pick", "--mesh", mesh, "--camera", cam, "--pixel", "50,50", "--pixel", "0,0", "--format", "text")
    assert r.code == 0
    lines = r.out.splitlines()
    assert len(lines) == 2
    assert "triangle 0" in lines[0] and "'square'" in lines[0]
    assert "miss" in lines[1]


def test_builtin_room_gpu_equals_cpu(vk):
    pixels = [f"{x},{y}" for x in range(0, 640, 97) for y in range(0, 480, 89)]
    args = ["pick", "--mesh", "builtin:room"]
    for p in pixels:
        args += ["--pixel", p]
    gpu = vk(*args)
    cpu = vk(*args, "--backend", "cpu")
    assert gpu.code == 0 and cpu.code == 0, gpu.err + cpu.err
    g, c = gpu.json_lines(), cpu.json_lines()
    assert len(g) == len(pixels) == len(c)
    assert sum(p["hit"] for p in g) > len(pixels) // 2
    for a, b in zip(g, c):
        assert a["triangle"] == b["triangle"] and a["object"] == b["object"]
        if a["hit"]:
            assert a["t"] == pytest.approx(b["t"], rel=1e-5)


def test_room_has_named_objects(vk):
    args = ["pick", "--mesh", "builtin:room"]
    for x in range(5, 640, 40):
        for y in range(5, 480, 40):
            args += ["--pixel", f"{x},{y}"]
    names = {p["object"]["name"] for p in vk(*args).json_lines() if p["hit"]}
    assert len(names) >= 3, names
