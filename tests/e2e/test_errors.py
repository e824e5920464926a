"""Every bad input of the CLI: a clear one-line error naming the problem, exit 2, no crash."""
import pytest

from conftest import SQUARE_OBJ, STATIC_CAMERA


def pick(vk, mesh, cam, *extra, env=None, check_validation=True):
    return vk("pick", "--mesh", mesh, "--camera", cam, "--pixel", "50,50", *extra, env=env,
              check_validation=check_validation)


def expect_input_error(r, *words):
    assert r.code == 2, (r.code, r.out, r.err)
    assert r.out == ""
    lines = [l for l in r.err.splitlines() if l.strip()]
    assert lines, "no error message"
    # Each phrase is one the message of this error alone has (not a letter or a key name
    # that any message could hold).
    for w in words:
        assert w in r.err, (w, r.err)


@pytest.fixture
def square(write):
    return write("square.obj", SQUARE_OBJ)


@pytest.fixture
def cam(write):
    return write("cam.json", STATIC_CAMERA)


def test_missing_mesh(vk, cam, tmp_path):
    expect_input_error(pick(vk, tmp_path / "nope.obj", cam), "nope.obj")


def test_unreadable_mesh(vk, cam, tmp_path):
    d = tmp_path / "dir.obj"
    d.mkdir()
    expect_input_error(pick(vk, d, cam), "dir.obj")


@pytest.mark.parametrize("body,words", [
    ("v 1 2\nf 1 1 1\n", ["bad.obj:1"]),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", ["bad.obj:4"]),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ["bad.obj:4", "face index 4 is out of range"]),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", ["bad.obj:4"]),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", ["bad.obj:4"]),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", ["bad.obj:4"]),
    ("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ["bad.obj:1"]),
    ("v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ["bad.obj:1"]),
    ("v 0 0 0\nbogus line\n", ["bad.obj:2"]),
    ("# nothing\nv 0 0 0\n", ["no triangles"]),
    ("", ["no triangles"]),
])
def test_malformed_obj(vk, write, cam, body, words):
    expect_input_error(pick(vk, write("bad.obj", body), cam), *words)


def test_unknown_mesh_extension(vk, write, cam):
    expect_input_error(pick(vk, write("mesh.xyz", "1 2 3"), cam), "mesh.xyz")


def test_unknown_builtin(vk):
    expect_input_error(vk("pick", "--mesh", "builtin:nosuch", "--pixel", "1,1"),
                       "unknown builtin scene 'nosuch'")


@pytest.mark.parametrize("change,words", [
    ({"width": None}, ['missing key "width"']),
    ({"colour": 3}, ['unknown key "colour"', "valid: o0, o1"]),
    ({"frustum": {"l": -1, "r": 1, "b": -1, "t": 1, "n": 1, "f": 100, "q": 1}},
     ['unknown key "frustum.q"', "valid in frustum: l, r, b, t, n, f"]),
    ({"frustum": {"l": -1, "r": 1, "b": -1, "t": 1, "n": 0, "f": 100}}, ["needs n > 0, got n = 0"]),
    ({"frustum": {"l": -1, "r": 1, "b": -1, "t": 1, "n": -1, "f": 100}}, ["needs n > 0, got n = -1"]),
    ({"frustum": {"l": -1, "r": 1, "b": -1, "t": 1, "n": 5, "f": 5}}, ["needs f > n, got n = 5, f = 5"]),
    ({"frustum": {"l": 1, "r": 1, "b": -1, "t": 1, "n": 1, "f": 5}}, ["needs l < r, got l = 1, r = 1"]),
    ({"frustum": {"l": -1, "r": 1, "b": 1, "t": -1, "n": 1, "f": 5}}, ["needs b < t, got b = 1, t = -1"]),
    ({"width": 0}, ['"width" must be in [1, 32768], got 0']),
    ({"height": 0}, ['"height" must be in [1, 32768], got 0']),
    ({"width": 10_000_000}, ['"width" must be in [1, 32768], got 10000000']),
    ({"width": "wide"}, ['"width" must be a positive integer, got "wide"']),
    ({"eye": [0, 0, "x"]}, ['"eye[2]" must be a number, got "x"']),
    ({"at": [0, 0, 0]}, ["at tau=0", "the eye coincides with the look-at point"]),
    ({"at": [0, -1, 0]}, ["at tau=0", "the up vector is parallel to the view direction"]),
])
def test_bad_camera(vk, write, square, change, words):
    cam = dict(STATIC_CAMERA)
    for k, v in change.items():
        if v is None:
            cam.pop(k)
        else:
            cam[k] = v
    expect_input_error(pick(vk, square, write("cam.json", cam)), *words)


def test_camera_not_json(vk, write, square):
    expect_input_error(pick(vk, square, write("cam.json", "{not json")), "cam.json")


def test_missing_camera_file(vk, square, tmp_path):
    expect_input_error(pick(vk, square, tmp_path / "none.json"), "none.json")


ANIMATED = {"o0": [0, 0, 0], "o1": [0, 0, 4], "a0": [0, 0, -1], "a1": [0, 0, 3], "duration": 2,
            "width": 100, "height": 100, "fovy_deg": 90, "near": 0.5, "far": 50}


@pytest.mark.parametrize("tau", ["-0.5", "2.5", "nan"])
def test_time_outside_animation(vk, write, square, tau):
    words = ["is not finite"] if tau == "nan" else ["outside the animation [0, 2]"]
    expect_input_error(pick(vk, square, write("cam.json", ANIMATED), "--time", tau),
                       f"tau={tau}", *words)


def test_degenerate_at_time(vk, write, square):
    # The eye moves from z = 0 to z = 2 while the look-at moves from z = 2 to z = 0: they
    # meet at tau = 1 (lam = 0.5), where the view direction is undefined.
    cam = dict(ANIMATED, o0=[0, 0, 0], o1=[0, 0, 2], a0=[0, 0, 2], a1=[0, 0, 0])
    cam = write("cam.json", cam)
    assert pick(vk, square, cam, "--time", "0.5").code == 0
    expect_input_error(pick(vk, square, cam, "--time", "1"), "at tau=1 the view is degenerate",
                       "the eye coincides with the look-at point")


def test_duration_required_and_positive(vk, write, square):
    cam = dict(ANIMATED)
    cam.pop("duration")
    expect_input_error(pick(vk, square, write("cam.json", cam)), 'missing key "duration"')
    expect_input_error(pick(vk, square, write("cam.json", dict(ANIMATED, duration=0))),
                       '"duration" must be > 0, got 0')


@pytest.mark.parametrize("pixel,words", [
    ("100,5", ["pixel (100, 5) is outside the 100x100 viewport"]),
    ("5,100", ["pixel (5, 100) is outside the 100x100 viewport"]),
    ("-1,5", ["bad --pixel '-1,5'", "non-negative integers"]),
    ("5", ["bad --pixel '5'", "expected X,Y"]),
    ("a,b", ["bad --pixel 'a,b'", "expected X,Y"]),
    ("1,2,3", ["bad --pixel '1,2,3'", "expected X,Y"]),
])
def test_bad_pixel(vk, square, cam, pixel, words):
    r = vk("pick", "--mesh", square, "--camera", cam, "--pixel", pixel)
    expect_input_error(r, *words)


def test_bad_backend(vk, square, cam):
    r = vk("pick", "--mesh", square, "--camera", cam, "--pixel", "1,1", "--backend", "cuda")
    assert r.code == 2 and r.out == "", (r.code, r.out, r.err)
    assert "--backend: cuda not in {vulkan,cpu}" in r.err, r.err


def test_no_vulkan_device(vk, square, cam, tmp_path):
    env = {"VK_ICD_FILENAMES": str(tmp_path / "none.json"), "VK_DRIVER_FILES": str(tmp_path / "none.json")}
    # The loader's own complaints reach the validation messenger here; they are expected.
    r = pick(vk, square, cam, env=env, check_validation=False)
    assert r.code == 1, (r.code, r.err)
    assert "no driver" in r.err
    assert "--backend cpu" in r.err
    # The CPU backend still answers.
    r = pick(vk, square, cam, "--backend", "cpu", env=env)
    assert r.code == 0 and r.json_lines()[0]["hit"] is True
