"""Fixtures of the Python package's tests: the package built into the build tree
(PYTHONPATH, set by ctest), the vkpick binary of the same build to compare with, and the
shared helpers of the end-to-end tests (the float64 oracle)."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

TESTS = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TESTS))
sys.path.insert(0, str(TESTS / "e2e"))  # float64_oracle: numpy only, no vkpick code
from suite_support import (IN_CI, own_cache, pytest_runtest_makereport,  # noqa: E402,F401
                           session_cache, shared_meshes, warm_driver_cache)

# Validation is on unless turned off explicitly (VKPICK_VALIDATION=0), as in tests/e2e.
os.environ.setdefault("VKPICK_VALIDATION", "1")
VALIDATION = os.environ["VKPICK_VALIDATION"] not in ("", "0")

VKPICK = os.environ.get("VKPICK_BIN", str(TESTS.parent / "build/host/vkpick"))


def run_cli(*args, check=True):
    """Runs the vkpick binary; returns (stdout, stderr), asserting exit 0 when check."""
    proc = subprocess.run([VKPICK, *map(str, args)], capture_output=True, text=True,
                          timeout=600, stdin=subprocess.DEVNULL)
    assert "validation:" not in proc.stderr, proc.stderr
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc.stdout, proc.stderr


@pytest.fixture(scope="session", autouse=True)
def validation_canary(session_cache):
    """With validation claimed, the test-only invalid Vulkan call must make a Scene fail
    with the layer's message (else validation is silently off and every check passes
    trivially); and when the run ends, no other message may have been reported, those at
    device and instance teardown included."""
    import gc

    import numpy as np
    import vkpick
    if not VALIDATION:
        yield
        return
    os.environ["VKPICK_TEST_INVALID_CALL"] = "1"
    try:
        with pytest.raises(RuntimeError, match="validation"):
            vkpick.Scene("builtin:tri").cast_rays(np.array([[0, 0, 3, 0, 0, -1]], np.float32))
    finally:
        del os.environ["VKPICK_TEST_INVALID_CALL"]
    gc.collect()
    canary = vkpick._vkpick.validation_messages_total()
    assert canary > 0
    yield
    gc.collect()  # every Scene of the run destroyed: its device and instance too
    extra = vkpick._vkpick.validation_messages_total() - canary
    assert extra == 0, f"{extra} Vulkan validation message(s) during the run (see stderr)"


def mesh_path(name):
    shared = shared_meshes()
    if shared is None:
        pytest.skip("../shared/meshes is not there")
    return shared / name


def write_json(path, value):
    path.write_text(json.dumps(value))
    return path


# The bunny's camera of the end-to-end tests: looking at it from the front, 160x120.
BUNNY_CAMERA = {"eye": [-0.02, 0.11, 0.25], "at": [-0.02, 0.1, 0.0], "width": 160, "height": 120,
                "fovy_deg": 40, "near": 0.01, "far": 10}
# An animated camera over the room (the builtin's own is at 640x480).
ROOM_CAMERA = {"o0": [-2.5, 1.6, 4.0], "o1": [2.0, 1.2, 3.0], "a0": [0, 0.9, -1], "a1": [0.5, 1.0, -1],
               "duration": 2.0, "up": [0, 1, 0], "width": 96, "height": 64,
               "frustum": {"l": -0.06, "r": 0.05, "b": -0.03, "t": 0.04, "n": 0.05, "f": 40}}


class DLPackOnly:
    """An array that speaks only DLPack (as torch tensors do), not __array__."""

    def __init__(self, a):
        self._a = a

    def __dlpack__(self, **kw):
        return self._a.__dlpack__(**kw)

    def __dlpack_device__(self):
        return self._a.__dlpack_device__()
