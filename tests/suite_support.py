"""What every pytest suite of vkpick shares (tests/e2e, tests/python): where the shared
meshes are, and the rule that in CI (CI=true), where ../shared is always there, a test that
skips is broken: the skip is made a failure. A conftest.py imports the hook below, which
registers it for its folder, and so are the fixtures that give every test its own pipeline
cache folder."""
import os
import pathlib
import shutil
import subprocess

import pytest

IN_CI = os.environ.get("CI") == "true"
# Set by scripts/sanitize: the run against the sanitized host (tests/e2e/conftest.py says
# what it leaves out).
SANITIZED = os.environ.get("VKPICK_SANITIZED") == "1"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """In CI a skip is a failure (with the skip's reason)."""
    outcome = yield
    report = outcome.get_result()
    if IN_CI and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr
        report.outcome = "failed"
        report.longrepr = f"CI=true (../shared is there): a skip fails: {reason}"


def shared_meshes():
    """../shared/meshes (or VKPICK_SHARED_MESHES), or None when it is not there."""
    env = os.environ.get("VKPICK_SHARED_MESHES")
    candidates = [env] if env else []
    candidates.append(str(pathlib.Path(__file__).resolve().parents[2] / "shared/meshes"))
    for c in candidates:
        if c and pathlib.Path(c).is_dir():
            return pathlib.Path(c)
    return None


# Mesa's own on-disk shader cache, inside XDG_CACHE_HOME beside vkpick's pipeline cache.
MESA_CACHE = "mesa_shader_cache_db"


@pytest.fixture(scope="session")
def warm_driver_cache(tmp_path_factory):
    """Mesa's shader cache after one vkpick run (VKPICK_BIN), or None without the binary;
    under ctest, the one its test_cache.driver fixture warmed (VKPICK_TEST_DRIVER_CACHE_DIR).

    llvmpipe compiles vkpick's shader in about a second, each process anew unless Mesa's
    cache has it, and the suites start hundreds of processes. Each test's cache folder gets
    a copy of this one: the driver's compile is warm, while vkpick's own pipeline cache
    ($XDG_CACHE_HOME/vkpick, what test_pipeline_cache.py tests) still starts empty."""
    ready = os.environ.get("VKPICK_TEST_DRIVER_CACHE_DIR")
    if ready and pathlib.Path(ready).is_dir():
        return pathlib.Path(ready)  # warmed once for the whole ctest run (tests/CMakeLists.txt)
    binary = os.environ.get("VKPICK_BIN")
    if not binary or not os.access(binary, os.X_OK):
        return None
    home = tmp_path_factory.mktemp("driver-cache")
    env = dict(os.environ, XDG_CACHE_HOME=str(home))
    env.pop("VKPICK_TEST_INVALID_CALL", None)
    r = subprocess.run([binary, "pick", "--mesh", "builtin:tri", "--pixel", "1,1"], env=env,
                       capture_output=True, text=True, timeout=300)
    warm = home / MESA_CACHE
    if r.returncode != 0 or not warm.is_dir():
        return None  # the tests then compile cold and report what fails
    return warm


def _fresh_cache(path, warm):
    path.mkdir(parents=True, exist_ok=True)
    if warm is not None:
        shutil.copytree(warm, path / MESA_CACHE)
    return path


@pytest.fixture(scope="session", autouse=True)
def session_cache(tmp_path_factory, warm_driver_cache):
    """A pipeline cache folder for what runs outside any one test (module fixtures)."""
    path = _fresh_cache(tmp_path_factory.mktemp("xdg-cache"), warm_driver_cache)
    os.environ["XDG_CACHE_HOME"] = str(path)


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch, warm_driver_cache):
    """Each test's vkpick runs have a pipeline cache folder of their own (XDG_CACHE_HOME):
    no cache left by another test changes them. It starts with a copy of the warm driver
    cache and no vkpick pipeline cache."""
    monkeypatch.setenv("XDG_CACHE_HOME",
                       str(_fresh_cache(tmp_path / "xdg-cache", warm_driver_cache)))
