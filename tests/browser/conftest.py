"""Fixtures of the viewer's browser tests (tests/browser): headless Chromium (Debian's
chromium package) driven by Playwright for Python, both installed by scripts/setup (the
browser never comes from Playwright's own download). Outside CI a machine without them
skips these tests; in CI (CI=true) a skip is a failure (suite_support)."""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

TESTS = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TESTS))
sys.path.insert(0, str(TESTS / "e2e"))  # serve_support: the HTTP server of the e2e tests
from suite_support import (IN_CI, own_cache, pytest_runtest_makereport,  # noqa: E402,F401
                           session_cache, shared_meshes, warm_driver_cache)

os.environ.setdefault("VKPICK_VALIDATION", "1")
VALIDATION = os.environ["VKPICK_VALIDATION"] not in ("", "0")
VKPICK = os.environ.get("VKPICK_BIN", str(TESTS.parent / "build/host/vkpick"))
CHROMIUM = os.environ.get("VKPICK_CHROMIUM", "/usr/bin/chromium")


def run_cli(*args):
    """Runs the vkpick binary; returns its stdout, asserting exit 0 and no validation message."""
    proc = subprocess.run([VKPICK, *map(str, args)], capture_output=True, text=True, timeout=600,
                          stdin=subprocess.DEVNULL)
    assert "validation:" not in proc.stderr, proc.stderr
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.fixture(scope="session", autouse=True)
def validation_canary(session_cache):
    """With validation claimed, the test-only invalid Vulkan call must fail vkpick with the
    layer's message: otherwise every "no validation: line" check passes trivially."""
    if not VALIDATION:
        return
    proc = subprocess.run([VKPICK, "pick", "--mesh", "builtin:tri", "--pixel", "1,1"], capture_output=True,
                          text=True, timeout=300, stdin=subprocess.DEVNULL,
                          env={**os.environ, "VKPICK_TEST_INVALID_CALL": "1"})
    assert proc.returncode == 1 and "vkpick: validation: " in proc.stderr, proc.stderr


@pytest.fixture(scope="session")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("Playwright is not installed (scripts/setup installs it into .venv)")
    if not shutil.which(CHROMIUM):
        pytest.skip(f"{CHROMIUM} is not there (scripts/setup installs Debian's chromium)")
    with sync_playwright() as p:
        # Headless (there is no display); no sandbox, which needs user namespaces root lacks here.
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        yield b
        b.close()
