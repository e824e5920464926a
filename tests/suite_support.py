"""What every pytest suite of vkpick shares (tests/e2e, tests/python): where the shared
meshes are, and the rule that in CI (CI=true), where ../shared is always there, a test that
skips is broken: the skip is made a failure. A conftest.py imports the hook below, which
registers it for its folder, and so are the fixtures that give every test its own pipeline
cache folder."""
import os
import pathlib

import pytest

IN_CI = os.environ.get("CI") == "true"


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


@pytest.fixture(scope="session", autouse=True)
def session_cache(tmp_path_factory):
    """A pipeline cache folder for what runs outside any one test (module fixtures)."""
    os.environ["XDG_CACHE_HOME"] = str(tmp_path_factory.mktemp("xdg-cache"))


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    """Each test's vkpick runs have a pipeline cache folder of their own (XDG_CACHE_HOME):
    no cache left by another test changes them."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg-cache"))
