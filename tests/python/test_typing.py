"""The package is typed (PEP 561, docs/python.md): `mypy --strict` accepts the package (its
annotations, py.typed and the native module's stub, which nanobind's stubgen writes at
build time) and a script written against docs/python.md, and reports each type error of a
script that misuses the API, on its own line. Only mypy reads these scripts; nothing runs."""
import os
import pathlib
import re
import subprocess
import sys

import vkpick

PACKAGE_ROOT = pathlib.Path(vkpick.__file__).resolve().parents[1]

GOOD = """
import numpy as np
import numpy.typing as npt
import vkpick

cam = vkpick.Camera(eye=[0, 1, 3], at=[0, 1, 0], width=8, height=6, fovy_deg=60)
scene = vkpick.Scene("builtin:room", accel="bvh")
rays: npt.NDArray[np.float32] = cam.rays(0.0)
ans = scene.cast_rays(rays, tmin=0.0)
t = ans["t_hit"]
blocked = scene.test_occlusions(rays)
view: vkpick.View = cam.view(0.5)
times = cam.frame_times()
n: int = cam.width * cam.height
fps: float = vkpick.DEFAULT_FPS
miss: int = vkpick.INVALID_ID
info: dict[str, object] = scene.info()
version: str = vkpick.__version__
"""

# Each misuse on the line its comment names; mypy must report exactly these lines.
BAD = """
import vkpick
cam = vkpick.Camera(eye=[0, 1, 3], at=[0, 1, 0], width=8, height=6)
vkpick.Scene(42)  # error: a mesh is a path or a name
scene = vkpick.Scene("builtin:room")
scene.cast_rays(cam.rays(0.0), tmin="near")  # error: tmin is a number
cam.rays("now")  # error: time is a number
w: str = cam.width  # error: width is an int
scene.frame(cam)  # error: frame needs a time
"""


def mypy(tmp_path, *args):
    env = dict(os.environ, MYPYPATH=str(PACKAGE_ROOT))
    proc = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental",
                           "--cache-dir", str(tmp_path / "mypy_cache"), *map(str, args)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
    return proc.returncode, proc.stdout + proc.stderr


def test_the_package_and_its_stub_pass_mypy_strict(tmp_path):
    assert (PACKAGE_ROOT / "vkpick/py.typed").is_file()
    assert (PACKAGE_ROOT / "vkpick/_vkpick.pyi").is_file()
    code, out = mypy(tmp_path, "-p", "vkpick")
    assert code == 0, out


def test_a_script_using_the_documented_api_passes_mypy_strict(tmp_path):
    (tmp_path / "good.py").write_text(GOOD)
    code, out = mypy(tmp_path, "good.py")
    assert code == 0, out


def test_misuse_is_reported_on_each_line(tmp_path):
    (tmp_path / "bad.py").write_text(BAD)
    code, out = mypy(tmp_path, "bad.py")
    want = {i + 1 for i, line in enumerate(BAD.split("\n")) if "# error:" in line}
    got = {int(m) for m in re.findall(r"^bad\.py:(\d+): error:", out, re.M)}
    assert code == 1 and got == want, out


def test_dir_shows_the_api_only():
    assert dir(vkpick) == sorted(vkpick.__all__)
    assert {"Scene", "Camera", "View", "HIT_DTYPE", "INVALID_ID", "DEFAULT_FPS"} <= set(dir(vkpick))
    assert not {"Any", "NamedTuple", "annotations", "json", "np", "os"} & set(dir(vkpick))
    for name in vkpick.__all__:
        getattr(vkpick, name)
