#!/usr/bin/env python3
"""pytest for ctest, with skips that do not read as passes (docs/TESTING.md, "Skips").

Usage: PYTHON run_pytest.py PYTEST_ARGS...  Runs pytest in this interpreter and exits with
pytest's status, except that a run which failed nothing but skipped a test exits 77 (the
tests' SKIP_RETURN_CODE: ctest reports it as skipped), and under CI (the CI variable set), where
every input must be present, exits 1 naming the skipped tests. Expected failures (xfail) are
not skips."""
import os
import sys

import pytest

# As `python -m pytest` does: the working directory first on the path, not this folder.
sys.path[0] = os.getcwd()


class Skips:
    def __init__(self):
        self.reasons = []

    def pytest_runtest_logreport(self, report):
        if report.skipped and not hasattr(report, "wasxfail"):
            reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr
            self.reasons.append(f"{report.nodeid}: {reason}")


def main():
    skips = Skips()
    status = int(pytest.main(sys.argv[1:], plugins=[skips]))
    if status != 0 or not skips.reasons:
        return status
    for reason in skips.reasons:
        print(f"skipped: {reason}")
    if os.environ.get("CI") is not None:
        print("run_pytest: CI is set: a skipped test is a failure (a missing input or tool)")
        return 1
    return 77


if __name__ == "__main__":
    sys.exit(main())
