"""`pip wheel .` makes a self-contained package: installed into a fresh virtual environment
and run from another folder, `import vkpick` loads the installed module (nothing from the
build tree), the environment's `vkpick` command works, and a script casting the rays of
camera.rays(t), from a mesh file and from arrays, gets the triangles of `vkpick frames`.

The wheel is built with the .venv's pinned scikit-build-core and nanobind
(--no-build-isolation: no download, the versions of python/requirements.txt), reusing the
main build's cargo target folder so the engine's crates are not compiled twice."""
import json
import os
import pathlib
import subprocess
import sys
import zipfile

import numpy as np

from conftest import BUNNY_CAMERA, VKPICK, mesh_path, write_json

SOURCE = pathlib.Path(os.environ.get("VKPICK_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))

SCRIPT = r"""
import json, sys
import numpy as np
import vkpick
mesh, cam_file, out = sys.argv[1:4]
print(json.dumps({"module": vkpick._vkpick.__file__, "package": vkpick.__file__}))
cam = vkpick.Camera.from_json(cam_file)
rays = cam.rays(0.0)
from_file = vkpick.Scene(mesh).cast_rays(rays)["primitive_ids"]
# The same triangles from arrays: this script's own OBJ reading (v and triangle f lines).
verts, faces = [], []
for line in open(mesh):
    p = line.split()
    if p and p[0] == "v":
        verts.append([float(c) for c in p[1:4]])
    elif p and p[0] == "f":
        idx = [int(c.split("/")[0]) - 1 for c in p[1:]]
        faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
from_arrays = vkpick.Scene.from_arrays(np.array(verts), np.array(faces)).cast_rays(rays)["primitive_ids"]
np.save(out + "/file.npy", from_file)
np.save(out + "/arrays.npy", from_arrays)
"""


def run(cmd, cwd, env=None):
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True,
                          timeout=1500, env=env)
    assert proc.returncode == 0, f"{cmd}\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return proc.stdout


def test_the_wheel_installs_into_a_fresh_venv_and_runs_from_elsewhere(tmp_path):
    mesh = mesh_path("stanford-bunny.obj")
    wheels = tmp_path / "wheels"
    cargo = os.environ.get("VKPICK_CARGO_TARGET_DIR")
    cargo_define = [f"--config-settings=cmake.define.VKPICK_CARGO_TARGET_DIR={cargo}"] if cargo else []
    # Built without optimization (CMake build type None: no -O flags), which compiles the
    # host in a fraction of Release's time; the engine is cargo's release build either way.
    # What is tested is the packaging, and the frame must still equal the Release build's
    # bit for bit (the host rounds alike at every level: -ffp-contract=off, SSE2).
    run([sys.executable, "-m", "pip", "wheel", SOURCE, "--no-deps", "--no-build-isolation",
         "--disable-pip-version-check", "-q", "-w", wheels, "--config-settings=cmake.build-type=None",
         *cargo_define], cwd=tmp_path)
    (wheel,) = wheels.glob("vkpick-*.whl")
    # Typed (PEP 561): the marker and the native module's stub beside it.
    names = zipfile.ZipFile(wheel).namelist()
    assert {"vkpick/py.typed", "vkpick/_vkpick.pyi", "vkpick/__init__.py"} <= set(names), names

    venv = tmp_path / "venv"
    run(["/usr/bin/python3", "-m", "venv", venv], cwd=tmp_path)
    numpy_pin = f"numpy=={np.__version__}"
    run([venv / "bin/pip", "install", "-q", "--disable-pip-version-check", numpy_pin, wheel], cwd=tmp_path)

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VKPICK_BIN")}
    env["PATH"] = f"{venv / 'bin'}:{env.get('PATH', '')}"
    # The environment's own command, found on its PATH.
    assert run(["vkpick", "--version"], cwd=elsewhere, env=env).startswith("vkpick 0.1.0")

    cam_file = write_json(elsewhere / "cam.json", BUNNY_CAMERA)
    (elsewhere / "script.py").write_text(SCRIPT)
    where = json.loads(run([venv / "bin/python", "script.py", mesh, cam_file, elsewhere],
                           cwd=elsewhere, env=env).splitlines()[0])
    site = venv / "lib"
    for f in where.values():
        assert pathlib.Path(f).resolve().is_relative_to(site.resolve()), where

    run(["vkpick", "frames", "--mesh", mesh, "--camera", cam_file, "--fps", "1", "--out",
         elsewhere / "frames", "--quiet"], cwd=elsewhere, env=env)
    frame = np.load(elsewhere / "frames/frame_00000.npy")
    want = frame["prim"].astype(np.int64)
    for name in ("file.npy", "arrays.npy"):
        ids = np.load(elsewhere / name).astype(np.int64)
        got = np.where(ids == 4294967295, -1, ids)
        np.testing.assert_array_equal(got, want, err_msg=name)
    assert (want >= 0).mean() > 0.2
    # The installed command and the build's give the same frame.
    run([VKPICK, "frames", "--mesh", mesh, "--camera", cam_file, "--fps", "1", "--out",
         elsewhere / "build_frames", "--quiet"], cwd=elsewhere)
    assert ((elsewhere / "build_frames/frame_00000.npy").read_bytes()
            == (elsewhere / "frames/frame_00000.npy").read_bytes())
