"""What every pytest suite of vkpick shares (tests/e2e, tests/python): where the shared
meshes are, and the rule that in CI (CI=true), where ../shared is always there, a test that
skips is broken: the skip is made a failure. A conftest.py imports the hook below, which
registers it for its folder."""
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
