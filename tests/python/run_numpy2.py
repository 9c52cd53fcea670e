"""python.numpy2: the binding's tests that need only numpy and pytest, run by the interpreter of
.venv-numpy2 (numpy 2 from PyPI, no system site packages; scripts/setup makes it).
Usage: run_numpy2.py VENV_PYTHON TEST_FILE...   (ctest runs it with /usr/bin/python3)
A missing environment fails under CI (CI set) and is skipped elsewhere (exit 77)."""
import os
import subprocess
import sys

SKIP = 77  # the test's SKIP_RETURN_CODE (tests/python/CMakeLists.txt)


def main():
    python, files = sys.argv[1], sys.argv[2:]
    if not os.access(python, os.X_OK):
        print(f"run_numpy2: {python} is missing: scripts/setup makes it", file=sys.stderr)
        return 1 if os.environ.get("CI") else SKIP
    env = dict(os.environ, FLUIDRAY_EXPECT_NUMPY="2")
    return subprocess.run([python, "-m", "pytest", "-q", "-p", "no:cacheprovider", *files],
                          env=env, timeout=280).returncode


if __name__ == "__main__":
    sys.exit(main())
