"""The counts scripts/test ends with: for each ctest run's JUnit file (ctest --output-junit),
how many tests passed, failed and were skipped or not run. Exits 1 when any failed, and in
CI (CI=true) when any was skipped or not run: there, ../shared is always beside the
checkout, so a skip is a broken test.

    python3 tests/junit_summary.py NAME=FILE.xml [NAME=FILE.xml ...]"""
import os
import sys
import xml.etree.ElementTree as ET


def counts(path):
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else root.findall("testsuite")
    passed = failed = skipped = 0
    for suite in suites:
        for case in suite.iter("testcase"):
            status = case.get("status", "")
            if case.find("failure") is not None or case.find("error") is not None or status == "fail":
                failed += 1
            elif case.find("skipped") is not None or status in ("notrun", "disabled", "skipped"):
                skipped += 1
            else:
                passed += 1
    return passed, failed, skipped


def main():
    bad = False
    for arg in sys.argv[1:]:
        name, _, path = arg.partition("=")
        passed, failed, skipped = counts(path)
        print(f"{name}: {passed} passed, {failed} failed, {skipped} skipped or not run")
        bad |= failed > 0 or (skipped > 0 and os.environ.get("CI") == "true")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
