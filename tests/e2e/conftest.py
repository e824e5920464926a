"""Shared fixtures of the end-to-end tests: the vkpick binary and small input files."""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from suite_support import (IN_CI, SANITIZED, own_cache, pytest_runtest_makereport,  # noqa: E402,F401
                           session_cache, shared_meshes, warm_driver_cache)

# SANITIZED (suite_support): ASan's shadow memory and quarantine inflate the resident set,
# so the memory-bound assertions hold only for the normal build (the main ctest run checks
# them).

# Left out of the sanitized run (scripts/sanitize), where they took a good part of its time;
# they run in the main ctest. The 8K frame checks a memory bound that only the main run
# measures (the sanitizers' shadow memory would swamp it), and its time goes to the engine
# and numpy. The other two spend their time in the CPU reference's brute force over large
# scenes (76,000 triangles; the room's every hit of every pixel of a polygon), the same
# loops that the other CPU-backend tests run on small ones, and in numpy and JSON on the
# test's side: no host code that the sanitized run leaves unexercised without them.
SANITIZED_LEAVES_OUT = (
    "test_frames.py::test_8k_frame_in_bounded_memory",
    "test_instances.py::test_repeated_meshes_are_instances_and_exact",
    "test_serve_queries.py::test_select_through_equals_per_pixel_lists_of_the_cpu_backend[region1]",
)


def pytest_collection_modifyitems(config, items):
    """Under the sanitizers, deselect SANITIZED_LEAVES_OUT (deselected, not skipped)."""
    if not SANITIZED:
        return
    keep, drop = [], []
    for item in items:
        (drop if any(s in item.nodeid for s in SANITIZED_LEAVES_OUT) else keep).append(item)
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep

VKPICK = os.environ.get("VKPICK_BIN", str(pathlib.Path(__file__).resolve().parents[2] / "build/host/vkpick"))

# Validation is on unless a run turns it off explicitly (VKPICK_VALIDATION=0): pytest run
# by hand is checked as under ctest. Every run that claims it proves it (validation_canary).
os.environ.setdefault("VKPICK_VALIDATION", "1")
VALIDATION = os.environ["VKPICK_VALIDATION"] not in ("", "0")


class Result:
    def __init__(self, proc):
        self.code = proc.returncode
        self.out = proc.stdout
        self.err = proc.stderr

    def json_lines(self):
        return [json.loads(line) for line in self.out.splitlines() if line.strip()]


# LeakSanitizer's own tracer occasionally dies stopping the threads of a process (lavapipe
# has many) and reports "LeakSanitizer has encountered a fatal error": the leak check did
# not run, nothing was found. Under the sanitizers such a run is made once more, from the
# same start (what its --out made is removed first: `frames` refuses a folder that already
# holds frames); a leak report ("detected memory leaks") or any other failure is never
# retried.
LSAN_TRACER_FAILED = "LeakSanitizer has encountered a fatal error"


def run(*args, env=None, timeout=300, check_validation=True):
    full_env = dict(os.environ)
    if env:
        full_env.update(env)
    outs = [pathlib.Path(args[i + 1]) for i, a in enumerate(args[:-1]) if str(a) == "--out"]
    made = [p for p in outs if not p.exists()]
    for attempt in range(2):
        if attempt:
            for p in made:
                shutil.rmtree(p) if p.is_dir() else p.unlink(missing_ok=True)
        proc = subprocess.run([VKPICK, *map(str, args)], capture_output=True, text=True,
                              env=full_env, timeout=timeout, stdin=subprocess.DEVNULL)
        if not (SANITIZED and attempt == 0 and proc.returncode != 0 and LSAN_TRACER_FAILED in proc.stderr
                and "detected memory leaks" not in proc.stderr):
            break
        print(f"LeakSanitizer's tracer failed; running again: {args}", file=sys.stderr)
    result = Result(proc)
    if check_validation:
        assert "validation:" not in result.err, result.err
    return result


@pytest.fixture(scope="session", autouse=True)
def validation_canary(session_cache):
    """With validation claimed, the deliberately invalid Vulkan call of the test-only switch
    must fail vkpick with the layer's message; else validation is silently off and every
    "no validation: line" check would pass trivially, so the whole run fails."""
    if not VALIDATION:
        return
    r = run("pick", "--mesh", "builtin:tri", "--pixel", "1,1",
            env={"VKPICK_TEST_INVALID_CALL": "1"}, check_validation=False)
    assert r.code == 1 and "vkpick: validation: " in r.err, (
        "VKPICK_VALIDATION is set but the validation layer reported nothing for an invalid "
        f"call: validation is off (exit {r.code}):\n{r.err}")


@pytest.fixture
def vk():
    return run


@pytest.fixture
def write(tmp_path):
    """write(name, text_or_json) -> path of a file in the test's temporary folder."""
    def _write(name, content):
        path = tmp_path / name
        path.write_text(content if isinstance(content, str) else json.dumps(content))
        return path
    return _write


# A unit square (two triangles) in the plane z = -5, facing a camera at the origin.
SQUARE_OBJ = """# square
o square
v -1 -1 -5
v 1 -1 -5
v 1 1 -5
v -1 1 -5
f 1 2 3 4
"""

# A static camera at the origin looking down -z with a 90 degree square frustum.
STATIC_CAMERA = {"eye": [0, 0, 0], "at": [0, 0, -1], "width": 100, "height": 100,
                 "frustum": {"l": -1, "r": 1, "b": -1, "t": 1, "n": 1, "f": 100}}


